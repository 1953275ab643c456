//! The three compiled networks and the policy that runs one of them.

use super::file::{PolicyError, PolicyFile};
use super::int8::{Int8Kernel, Int8Mlp, Int8PolicyFile};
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

/// The int8 walking teacher ([`WalkingMlp`]'s shape).
pub type WalkingInt8Mlp<'w> = Int8Mlp<'w, WALKING_OBS_DIM, 128, 128, 128, WALKING_ACTION_DIM>;
/// The int8 wheeled teacher ([`WheeledMlp`]'s shape).
pub type WheeledInt8Mlp<'w> = Int8Mlp<'w, WHEELED_OBS_DIM, 128, 128, 128, WHEELED_ACTION_DIM>;
/// The int8 student ([`StudentMlp`]'s shape).
pub type StudentInt8Mlp<'w> = Int8Mlp<'w, STUDENT_OBS_DIM, 512, 256, 128, STUDENT_ACTION_DIM>;

/// Observation normaliser `(x - mean) / std`, carried by the policy file (rsl_rl's empirical
/// normalisation, baked into the exported policy as rsl_rl's exporter does).
#[derive(Clone, Copy, Debug)]
pub struct Normaliser<'w> {
    values: NormaliserValues<'w>,
}

/// Where a normaliser's values are: f32s (an f32 file's parameters) or an int8 file's
/// little-endian bytes, read in place.
#[derive(Clone, Copy, Debug)]
enum NormaliserValues<'w> {
    Floats { mean: &'w [f32], std: &'w [f32] },
    Bytes { mean: &'w [u8], std: &'w [u8] },
}

impl Normaliser<'_> {
    fn apply<const N: usize>(&self, x: &mut [f32; N]) {
        match self.values {
            NormaliserValues::Floats { mean, std } => {
                for ((v, m), s) in x.iter_mut().zip(mean).zip(std) {
                    *v = (*v - m) / s;
                }
            }
            NormaliserValues::Bytes { mean, std } => {
                let (mean, std) = (mean.as_chunks::<4>().0, std.as_chunks::<4>().0);
                for ((v, m), s) in x.iter_mut().zip(mean).zip(std) {
                    *v = (*v - f32::from_le_bytes(*m)) / f32::from_le_bytes(*s);
                }
            }
        }
    }
}

/// A normaliser's mean and std, borrowed from a file's parameters.
type MeanStd<'p, T> = (&'p [T], &'p [T]);

/// Splits a normaliser's mean and std, `n` entries each, off the front of `params` when the file
/// has one (`present`); returns them and the layers' parameters.
fn split_normaliser<T>(
    params: &[T],
    present: bool,
    n: usize,
) -> Result<(Option<MeanStd<'_, T>>, &[T]), PolicyError> {
    if !present {
        return Ok((None, params));
    }
    let (mean, rest) = params
        .split_at_checked(n)
        .ok_or(PolicyError::ShapeMismatch)?;
    let (std, layers) = rest.split_at_checked(n).ok_or(PolicyError::ShapeMismatch)?;
    Ok((Some((mean, std)), layers))
}

/// The arithmetic a policy runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// f32 weights and activations (`PolicyFile`).
    F32,
    /// int8 weights, int16 activations, int32 sums (`Int8PolicyFile`, [`super::int8`]).
    Int8,
}

#[derive(Clone, Copy, Debug)]
enum Network<'w> {
    Walking(WalkingMlp<'w>),
    Wheeled(WheeledMlp<'w>),
    Student(StudentMlp<'w>),
    WalkingInt8(WalkingInt8Mlp<'w>),
    WheeledInt8(WheeledInt8Mlp<'w>),
    StudentInt8(StudentInt8Mlp<'w>),
}

/// A checked policy, ready to run: one of the three networks, in f32 or int8, plus its optional
/// normaliser.
#[derive(Clone, Copy, Debug)]
pub struct Policy<'w> {
    network: Network<'w>,
    normaliser: Option<Normaliser<'w>>,
    /// The kernel of the int8 networks.
    kernel: Int8Kernel,
}

impl<'w> Policy<'w> {
    /// Builds the policy of `file` over `params`, which must be that file's parameters bit for bit
    /// (copied with [`PolicyFile::read_params`], or viewed in place by a firmware); this is checked.
    pub fn new(file: &PolicyFile<'_>, params: &'w [f32]) -> Result<Self, PolicyError> {
        if !file.params_match(params) {
            return Err(PolicyError::ParamsMismatch);
        }
        let header = file.header();
        let inputs = header.shape.input as usize;
        let (normaliser, layers) = split_normaliser(params, header.normaliser, inputs)?;
        let normaliser = normaliser.map(|(mean, std)| Normaliser {
            values: NormaliserValues::Floats { mean, std },
        });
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
            kernel: Int8Kernel::best(),
        })
    }

    /// Builds the int8 policy of `file`, reading its parameters in place (they may stay in
    /// flash). Runs with this machine's fastest kernel ([`Int8Kernel::best`]).
    pub fn from_int8(file: &Int8PolicyFile<'w>) -> Result<Self, PolicyError> {
        let header = file.header();
        let input_bytes = 4 * header.shape.input as usize;
        let (normaliser, layers) =
            split_normaliser(file.params_bytes(), header.normaliser, input_bytes)?;
        let normaliser = normaliser.map(|(mean, std)| Normaliser {
            values: NormaliserValues::Bytes { mean, std },
        });
        let network = match header.action_kind {
            ActionKind::Walking => {
                Network::WalkingInt8(Int8Mlp::from_bytes(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
            ActionKind::Wheeled => {
                Network::WheeledInt8(Int8Mlp::from_bytes(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
            ActionKind::Student => {
                Network::StudentInt8(Int8Mlp::from_bytes(layers).ok_or(PolicyError::ShapeMismatch)?)
            }
        };
        Ok(Self {
            network,
            normaliser,
            kernel: Int8Kernel::best(),
        })
    }

    /// Which policy this is.
    pub fn kind(&self) -> ActionKind {
        match self.network {
            Network::Walking(_) | Network::WalkingInt8(_) => ActionKind::Walking,
            Network::Wheeled(_) | Network::WheeledInt8(_) => ActionKind::Wheeled,
            Network::Student(_) | Network::StudentInt8(_) => ActionKind::Student,
        }
    }

    /// The arithmetic this policy runs in.
    pub fn precision(&self) -> Precision {
        match self.network {
            Network::Walking(_) | Network::Wheeled(_) | Network::Student(_) => Precision::F32,
            _ => Precision::Int8,
        }
    }

    /// The same policy with its int8 layers run by `kernel` (every kernel gives the same bits:
    /// for tests and benchmarks). No effect on an f32 policy.
    pub fn with_int8_kernel(mut self, kernel: Int8Kernel) -> Self {
        self.kernel = kernel;
        self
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
            Network::WalkingInt8(net) => self.run_int8(net, obs, action),
            Network::WheeledInt8(net) => self.run_int8(net, obs, action),
            Network::StudentInt8(net) => self.run_int8(net, obs, action),
        }
    }

    fn run_int8<
        const IN: usize,
        const H1: usize,
        const H2: usize,
        const H3: usize,
        const OUT: usize,
    >(
        &self,
        net: &Int8Mlp<'_, IN, H1, H2, H3, OUT>,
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
        net.forward_with(self.kernel, &x, out);
        true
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
