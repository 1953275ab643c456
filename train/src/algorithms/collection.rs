//! Collection rounds: the labelled states that behaviour cloning, DAgger and distillation fit.
//! Every round, the first and each DAgger round alike, is one call of [`collect_teacher_rows`]
//! (a teacher cloned from an expert) or [`collect_student_rows`] (the student distilled), with the
//! labeller ([`experts::Labeller`]: the analytic wheeled driver, the walking expert, or a teacher
//! network, [`TeacherNetwork`]) and, in a DAgger round, the network being trained driving.

use controller::actuate::{as_student_action, clip_raw};
use controller::layout::{ActionKind, MAX_ACTION_DIM};
use controller::policy::Policy;
use experts::Labeller;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;

use super::distillation::Dataset;
use crate::modules::{Batch, Mlp, standard_normal};

/// A teacher policy (walking or wheeled) as a [`Labeller`]: its deterministic mean through the
/// controller's inference, from the environments' observations of its kind (their own, or their
/// shadow while a student drives).
pub struct TeacherNetwork<'p> {
    policy: &'p Policy<'p>,
}

impl<'p> TeacherNetwork<'p> {
    /// The labeller of `policy` (a walking or wheeled teacher).
    pub fn new(policy: &'p Policy<'p>) -> Self {
        Self { policy }
    }
}

impl Labeller for TeacherNetwork<'_> {
    fn kind(&self) -> ActionKind {
        self.policy.kind()
    }

    fn reads_observations(&self) -> bool {
        true
    }

    fn label(&mut self, env: &VecEnv) -> Vec<f32> {
        let kind = self.policy.kind();
        // Its own observation when it drives, else the shadow of its kind, whose last action is its
        // own label (a student labelling a student's rows reads the shadow too).
        let obs = if env.config().shadow == Some(kind) || env.config().kind != kind {
            env.shadow_observations()
        } else {
            env.observations()
        };
        infer_all(self.policy, obs, kind.obs_dim(), kind.action_dim())
    }
}

/// `policy`'s action for every row of `obs` (rows of `width`), the first `action_dim` outputs each.
fn infer_all(policy: &Policy<'_>, obs: &[f32], width: usize, action_dim: usize) -> Vec<f32> {
    obs.par_chunks(width)
        .flat_map_iter(|o| {
            let mut out = [0.0; MAX_ACTION_DIM];
            policy.infer(o, &mut out);
            out.into_iter().take(action_dim)
        })
        .collect()
}

/// One round of a teacher's cloning: steps `env` (the teacher's mode's environments) for `steps`
/// ticks and records each state's teacher observation with `labeller`'s action as its label. The
/// environments are driven by the labels, or by `driver` (the clone: DAgger, so the data covers
/// the states it reaches), each raw action then `expert_share x label + (1 - expert_share) x
/// driver's` (beta-DAgger, Ross et al. 2011, blended rather than switched: it keeps the robot near
/// the expert's own states). Gaussian noise of `noise_std` (seeded from `seed`) is added to every
/// driving action, for more states.
pub fn collect_teacher_rows(
    mut env: VecEnv,
    labeller: &mut dyn Labeller,
    driver: Option<&Mlp>,
    expert_share: f32,
    noise_std: f32,
    steps: usize,
    seed: u64,
) -> Dataset {
    let (n, od, ad) = (env.num_envs(), env.obs_dim(), env.action_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut data = Dataset {
        obs_dim: od,
        act_dim: ad,
        ..Dataset::default()
    };
    for _ in 0..steps {
        let obs = env.observations().to_vec();
        let labels = labeller.label(&env);
        let mut actions = match driver {
            None => labels.clone(),
            Some(net) => net
                .forward(&Batch::from_rows(&obs, n, od))
                .as_slice()
                .iter()
                .zip(&labels)
                .map(|(c, e)| expert_share * e + (1.0 - expert_share) * c)
                .collect(),
        };
        if noise_std > 0.0 {
            actions
                .iter_mut()
                .for_each(|a| *a += noise_std * standard_normal(&mut rng));
        }
        data.obs.extend_from_slice(&obs);
        data.act.extend_from_slice(&labels);
        env.step(&actions);
    }
    data
}

/// One round of the student's distillation in the environments of `cfg` (one mode's): for `steps`
/// ticks, each state's student observation (mode one-hot appended) with `labeller`'s action,
/// clipped and mapped to the student's 20-d action, as its label. The labeller's own actions drive
/// (the environments act in its action space and compute the student's observation beside), or
/// `driver` (a student policy, its deterministic mean: DAgger, the data then covers the states the
/// student reaches) while the labeller still labels every state. A labelling network then reads the
/// environments' shadow observation of its kind, whose last-action term is its own label, as when
/// it drives.
pub fn collect_student_rows(
    model: RobotModel,
    mut cfg: EnvConfig,
    labeller: &mut dyn Labeller,
    driver: Option<&Policy<'_>>,
    steps: usize,
) -> Dataset {
    let kind = labeller.kind();
    let mode = cfg.mode;
    if driver.is_some() {
        cfg.kind = ActionKind::Student;
        if labeller.reads_observations() {
            cfg.shadow = Some(kind);
        }
    } else {
        cfg.kind = kind;
        cfg.shadow = Some(ActionKind::Student);
    }
    let mut env = VecEnv::new(model, cfg);
    let (od, ad) = (env.obs_dim(), env.action_dim());
    let label_dim = kind.action_dim();
    let mut data = Dataset::student();
    for _ in 0..steps {
        let raw = labeller.label(&env);
        let clipped: Vec<[f32; MAX_ACTION_DIM]> = raw
            .chunks(label_dim)
            .map(|a| {
                let mut full = [0.0; MAX_ACTION_DIM];
                full[..label_dim].copy_from_slice(a);
                clip_raw(&full).unwrap_or([0.0; MAX_ACTION_DIM])
            })
            .collect();
        for a in &clipped {
            data.act.extend(as_student_action(kind, mode, a));
        }
        let actions = match driver {
            None => {
                data.obs.extend_from_slice(env.shadow_observations());
                raw
            }
            Some(student) => {
                data.obs.extend_from_slice(env.observations());
                if labeller.reads_observations() {
                    env.set_shadow_last_actions(&clipped);
                }
                infer_all(student, env.observations(), od, ad)
            }
        };
        env.step(&actions);
    }
    data
}
