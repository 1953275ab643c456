//! The three compiled networks and the policy that runs one of them.

use super::file::{PolicyError, PolicyFile};
use super::mlp::Mlp;
use crate::layout::{
    ActionKind, MAX_ACTION_DIM, STUDENT_ACTION_DIM, STUDENT_OBS_DIM, WALKING_ACTION_DIM,
    WALKING_OBS_DIM, WHEELED_ACTION_DIM, WHEELED_OBS_DIM,
};

/// The walking teacher: 246 -> 128 -> 128 -> 128 -> 12.
pub type WalkingMlp<'w> = Mlp<'w, WALKING_OBS_DIM, 128, 128, 128, WALKING_ACTION_DIM>;
/// The wheeled teacher: 247 -> 128 -> 128 -> 128 -> 16.
pub type WheeledMlp<'w> = Mlp<'w, WHEELED_OBS_DIM, 128, 128, 128, WHEELED_ACTION_DIM>;
/// The mode-conditioned student: 260 -> 512 -> 256 -> 128 -> 20.
pub type StudentMlp<'w> = Mlp<'w, STUDENT_OBS_DIM, 512, 256, 128, STUDENT_ACTION_DIM>;

// The file header's shape table and the compiled types must agree; a mismatch fails the build.
const _: () = {
    use super::file::NetworkShape;
    assert!(NetworkShape::for_kind(ActionKind::Walking).layer_params() == WalkingMlp::PARAMS);
    assert!(NetworkShape::for_kind(ActionKind::Wheeled).layer_params() == WheeledMlp::PARAMS);
    assert!(NetworkShape::for_kind(ActionKind::Student).layer_params() == StudentMlp::PARAMS);
};

/// Observation normaliser `(x - mean) / std`, carried by the policy file (rsl_rl's empirical
/// normalisation, baked into the exported policy as rsl_rl's exporter does).
#[derive(Clone, Copy, Debug)]
pub struct Normaliser<'w> {
    mean: &'w [f32],
    std: &'w [f32],
}

impl Normaliser<'_> {
    fn apply<const N: usize>(&self, x: &mut [f32; N]) {
        for ((v, m), s) in x.iter_mut().zip(self.mean).zip(self.std) {
            *v = (*v - m) / s;
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Network<'w> {
    Walking(WalkingMlp<'w>),
    Wheeled(WheeledMlp<'w>),
    Student(StudentMlp<'w>),
}

/// A checked policy, ready to run: one of the three networks plus its optional normaliser.
#[derive(Clone, Copy, Debug)]
pub struct Policy<'w> {
    network: Network<'w>,
    normaliser: Option<Normaliser<'w>>,
}

impl<'w> Policy<'w> {
    /// Builds the policy of `file` over `params`, which must be that file's parameters bit for bit
    /// (copied with [`PolicyFile::read_params`], or viewed in place by a firmware); this is checked.
    pub fn new(file: &PolicyFile<'_>, params: &'w [f32]) -> Result<Self, PolicyError> {
        if !file.params_match(params) {
            return Err(PolicyError::ParamsMismatch);
        }
        let header = file.header();
        let (normaliser, layers) = if header.normaliser {
            let n = header.shape.input as usize;
            let (mean, rest) = params
                .split_at_checked(n)
                .ok_or(PolicyError::ShapeMismatch)?;
            let (std, layers) = rest.split_at_checked(n).ok_or(PolicyError::ShapeMismatch)?;
            (Some(Normaliser { mean, std }), layers)
        } else {
            (None, params)
        };
        let network = match header.action_kind {
            ActionKind::Walking => {
                Network::Walking(Mlp::from_params(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
            ActionKind::Wheeled => {
                Network::Wheeled(Mlp::from_params(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
            ActionKind::Student => {
                Network::Student(Mlp::from_params(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
        };
        Ok(Self {
            network,
            normaliser,
        })
    }

    /// Which policy this is.
    pub fn kind(&self) -> ActionKind {
        match self.network {
            Network::Walking(_) => ActionKind::Walking,
            Network::Wheeled(_) => ActionKind::Wheeled,
            Network::Student(_) => ActionKind::Student,
        }
    }

    /// Runs the network on the first `kind().obs_dim()` entries of `obs`, writing the first
    /// `kind().action_dim()` entries of `action` (the rest are zeroed). Returns `false`, leaving
    /// `action` zeroed, if `obs` is too short. Never panics, never allocates.
    pub fn infer(&self, obs: &[f32], action: &mut [f32; MAX_ACTION_DIM]) -> bool {
        *action = [0.0; MAX_ACTION_DIM];
        match &self.network {
            Network::Walking(net) => self.run(net, obs, action),
            Network::Wheeled(net) => self.run(net, obs, action),
            Network::Student(net) => self.run(net, obs, action),
        }
    }

    fn run<const IN: usize, const H1: usize, const H2: usize, const H3: usize, const OUT: usize>(
        &self,
        net: &Mlp<'_, IN, H1, H2, H3, OUT>,
        obs: &[f32],
        action: &mut [f32; MAX_ACTION_DIM],
    ) -> bool {
        let (Some(x), Some(out)) = (obs.first_chunk::<IN>(), action.first_chunk_mut::<OUT>())
        else {
            return false;
        };
        let mut x = *x;
        if let Some(n) = &self.normaliser {
            n.apply(&mut x);
        }
        net.forward(&x, out);
        true
    }
}
