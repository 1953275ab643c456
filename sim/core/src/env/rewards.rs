//! The reward of REFERENCE 4 as named terms, each logged separately.

/// Number of reward terms.
pub const NUM_REWARD_TERMS: usize = 10;

/// Names of the terms, in [`RewardTerms::as_array`] order.
pub const REWARD_TERMS: [&str; NUM_REWARD_TERMS] = [
    "track_lin_vel_xy_exp",
    "track_ang_vel_z_exp",
    "lin_vel_z_l2",
    "ang_vel_xy_l2",
    "dof_torques_l2",
    "dof_acc_l2",
    "action_rate_l2",
    "feet_air_time",
    "undesired_contacts",
    "termination",
];

/// One term of the reward; its discriminant is its index in [`REWARD_TERMS`] and in every per-term
/// array (`EpisodeEnd::terms`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub enum RewardTerm {
    /// `track_lin_vel_xy_exp`.
    TrackLinVelXyExp = 0,
    /// `track_ang_vel_z_exp`.
    TrackAngVelZExp = 1,
    /// `lin_vel_z_l2`.
    LinVelZL2 = 2,
    /// `ang_vel_xy_l2`.
    AngVelXyL2 = 3,
    /// `dof_torques_l2`.
    DofTorquesL2 = 4,
    /// `dof_acc_l2`.
    DofAccL2 = 5,
    /// `action_rate_l2`.
    ActionRateL2 = 6,
    /// `feet_air_time`.
    FeetAirTime = 7,
    /// `undesired_contacts`.
    UndesiredContacts = 8,
    /// `termination`.
    Termination = 9,
}

impl RewardTerm {
    /// Its name, as in [`REWARD_TERMS`] and a `[rewards]` config section.
    pub const fn name(self) -> &'static str {
        REWARD_TERMS[self as usize]
    }
}

/// One number per reward term (REFERENCE 4, Isaac Lab's `RewardsCfg`): a step's unweighted values
/// ([`RewardTerms::compute`]) or the weights ([`RewardWeights`], the same type). The weights below
/// are the walking mode's; the two walking terms are zeroed for wheeled mode as the paper says
/// (section 4.4), where the reference repository leaves them on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RewardTerms {
    /// Linear velocity tracking, +1.0, `exp(-|cmd_xy - v_xy|^2 / 0.25)`.
    pub track_lin_vel_xy_exp: f32,
    /// Yaw-rate tracking, +0.5, `exp(-(cmd_wz - w_z)^2 / 0.25)`.
    pub track_ang_vel_z_exp: f32,
    /// Vertical velocity, -2.0, `v_z^2`.
    pub lin_vel_z_l2: f32,
    /// Roll and pitch rates, -0.05, `w_x^2 + w_y^2`.
    pub ang_vel_xy_l2: f32,
    /// Joint torques, -1e-5, `sum tau^2`.
    pub dof_torques_l2: f32,
    /// Joint accelerations, -2.5e-7, `sum qdd^2`.
    pub dof_acc_l2: f32,
    /// Action rate, -0.01, `|a_t - a_{t-1}|^2` (raw actions).
    pub action_rate_l2: f32,
    /// Feet air time, +0.125, `sum (t_air - 0.5) first_contact`, zero for `|cmd_xy| <= 0.1`.
    pub feet_air_time: f32,
    /// Thigh contacts above 1 N, -1.0 each.
    pub undesired_contacts: f32,
    /// A step that ends the episode other than by time-out: a fall or a frame the controller rejects
    /// (Isaac Lab's `is_terminated`), 1 on that step. Weight 0: the reference's `RewardsCfg` has no
    /// such term; a training option (`[rewards]` in a `train` config) that prices a fall beyond the
    /// future reward it forfeits.
    pub termination: f32,
}

/// The reward's weights: one per term, the same type as a step's values.
pub type RewardWeights = RewardTerms;

impl RewardTerms {
    /// Walking mode.
    pub const WALKING: RewardWeights = RewardWeights {
        track_lin_vel_xy_exp: 1.0,
        track_ang_vel_z_exp: 0.5,
        lin_vel_z_l2: -2.0,
        ang_vel_xy_l2: -0.05,
        dof_torques_l2: -1e-5,
        dof_acc_l2: -2.5e-7,
        action_rate_l2: -0.01,
        feet_air_time: 0.125,
        undesired_contacts: -1.0,
        termination: 0.0,
    };
    /// Wheeled mode: the walking terms off (paper section 4.4).
    pub const WHEELED: RewardWeights = RewardWeights {
        feet_air_time: 0.0,
        undesired_contacts: 0.0,
        ..Self::WALKING
    };

    /// The numbers in [`REWARD_TERMS`] order.
    pub fn as_array(&self) -> [f32; NUM_REWARD_TERMS] {
        [
            self.track_lin_vel_xy_exp,
            self.track_ang_vel_z_exp,
            self.lin_vel_z_l2,
            self.ang_vel_xy_l2,
            self.dof_torques_l2,
            self.dof_acc_l2,
            self.action_rate_l2,
            self.feet_air_time,
            self.undesired_contacts,
            self.termination,
        ]
    }

    /// These numbers with the term `name` ([`REWARD_TERMS`]) set to `weight`, or `None` for a name
    /// that is not a term.
    pub fn with(mut self, name: &str, weight: f32) -> Option<Self> {
        let slot = match name {
            "track_lin_vel_xy_exp" => &mut self.track_lin_vel_xy_exp,
            "track_ang_vel_z_exp" => &mut self.track_ang_vel_z_exp,
            "lin_vel_z_l2" => &mut self.lin_vel_z_l2,
            "ang_vel_xy_l2" => &mut self.ang_vel_xy_l2,
            "dof_torques_l2" => &mut self.dof_torques_l2,
            "dof_acc_l2" => &mut self.dof_acc_l2,
            "action_rate_l2" => &mut self.action_rate_l2,
            "feet_air_time" => &mut self.feet_air_time,
            "undesired_contacts" => &mut self.undesired_contacts,
            "termination" => &mut self.termination,
            _ => return None,
        };
        *slot = weight;
        Some(self)
    }
}

/// What one step's reward is computed from, in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardInputs<'a> {
    /// `|cmd_xy - v_xy|^2`, (m/s)^2.
    pub lin_vel_error_sq: f32,
    /// `(cmd_wz - w_z)^2`, (rad/s)^2.
    pub yaw_rate_error_sq: f32,
    /// Base linear velocity, m/s.
    pub lin_vel_m_s: [f32; 3],
    /// Base angular velocity, rad/s.
    pub ang_vel_rad_s: [f32; 3],
    /// Joint torques, N m.
    pub torques_nm: &'a [f32],
    /// Joint accelerations, rad/s^2.
    pub joint_acc_rad_s2: &'a [f32],
    /// This step's and the previous step's raw actions.
    pub action: &'a [f32],
    /// See [`Self::action`].
    pub previous_action: &'a [f32],
    /// `sum (t_air - 0.5 s)` over the feet that touched down this step, s.
    pub air_time_s: f32,
    /// Whether the command moves (`|cmd_xy| > 0.1 m/s`): the air time counts only then.
    pub commanded_motion: bool,
    /// Whether a thigh pushed on anything with more than 1 N.
    pub thigh_contact: bool,
    /// Whether the step ended the episode in a fall.
    pub fell: bool,
}

impl RewardTerms {
    /// Each term of REFERENCE 4 from `s`.
    pub fn compute(s: &RewardInputs<'_>) -> Self {
        let [_, _, v_z] = s.lin_vel_m_s;
        let [w_x, w_y, _] = s.ang_vel_rad_s;
        let one_if = |b: bool| if b { 1.0 } else { 0.0 };
        Self {
            track_lin_vel_xy_exp: (-s.lin_vel_error_sq / 0.25).exp(),
            track_ang_vel_z_exp: (-s.yaw_rate_error_sq / 0.25).exp(),
            lin_vel_z_l2: v_z * v_z,
            ang_vel_xy_l2: w_x * w_x + w_y * w_y,
            dof_torques_l2: sq(s.torques_nm),
            dof_acc_l2: sq(s.joint_acc_rad_s2),
            action_rate_l2: s
                .action
                .iter()
                .zip(s.previous_action)
                .map(|(a, p)| (a - p) * (a - p))
                .sum(),
            feet_air_time: if s.commanded_motion {
                s.air_time_s
            } else {
                0.0
            },
            undesired_contacts: one_if(s.thigh_contact),
            termination: one_if(s.fell),
        }
    }

    /// Each term's share of the step's reward, `w_i f_i dt`, in [`REWARD_TERMS`] order.
    pub fn weighted(&self, w: &RewardWeights, dt_s: f32) -> [f32; NUM_REWARD_TERMS] {
        let (values, weights) = (self.as_array(), w.as_array());
        core::array::from_fn(|k| values[k] * weights[k] * dt_s)
    }

    /// The step's reward, `sum w_i f_i dt` (Isaac Lab scales by the step, REFERENCE 4).
    pub fn total(&self, w: &RewardWeights, dt_s: f32) -> f32 {
        self.as_array()
            .iter()
            .zip(w.as_array())
            .map(|(v, w)| v * w)
            .sum::<f32>()
            * dt_s
    }
}

/// Squared norm.
pub(crate) fn sq(v: &[f32]) -> f32 {
    v.iter().map(|x| x * x).sum()
}
