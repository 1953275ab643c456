//! Loading policy files for the simulator.

use std::path::{Path, PathBuf};

use controller::policy::int8::Int8PolicyFile;
use controller::policy::{Policy, PolicyFile};

use crate::error::SimError;

/// The output bias of [`PolicyData::with_outputs_pinned`]: far beyond the action clip, so no
/// observation brings an output back inside it.
pub const PINNED_OUTPUT: f32 = 1.0e3;

/// `policy/<name>` in the fixtures folder ([`crate::fixtures::dir`]).
pub fn fixture_policy(name: &str) -> PathBuf {
    crate::fixtures::path("policy").join(name)
}

/// The shipped student if it exists, else the untrained student (with `true`: untrained).
pub fn default_policy_path() -> (PathBuf, bool) {
    let trained = fixture_policy("student.postcard");
    if trained.exists() {
        (trained, false)
    } else {
        (fixture_policy("untrained_student.postcard"), true)
    }
}

/// `path` as a report shows it: relative to the repository when it lies inside it (so committed run
/// folders hold no machine's paths), with `.` and `..` resolved lexically; as given otherwise.
pub fn shown_path(path: &std::path::Path) -> String {
    use std::path::{Component, PathBuf};
    let normal = |p: &std::path::Path| {
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other),
            }
        }
        out
    };
    let absolute = |p: &std::path::Path| match std::env::current_dir() {
        Ok(here) if p.is_relative() => here.join(p),
        _ => p.to_path_buf(),
    };
    let root = normal(&absolute(&crate::fixtures::repository_root()));
    let path = normal(&absolute(path));
    path.strip_prefix(&root)
        .unwrap_or(&path)
        .display()
        .to_string()
}

/// A checked policy file and its parameters in RAM: an f32 file's parameters copied out, an int8
/// file's read in place (`params` empty).
#[derive(Clone, Debug)]
pub struct PolicyData {
    bytes: Vec<u8>,
    params: Vec<f32>,
    int8: bool,
}

impl PolicyData {
    /// Reads and checks the file at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let bytes = std::fs::read(path).map_err(|e| SimError::read(path, e))?;
        Self::from_bytes(bytes)
    }

    /// Checks `bytes`, an f32 or an int8 policy file (told apart by their magic).
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, SimError> {
        if Int8PolicyFile::is_int8(&bytes) {
            Int8PolicyFile::parse(&bytes)?;
            return Ok(Self {
                bytes,
                params: Vec::new(),
                int8: true,
            });
        }
        let file = PolicyFile::parse(&bytes)?;
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params)?;
        Ok(Self {
            bytes,
            params,
            int8: false,
        })
    }

    /// The file's stored CRC-32, which identifies it (f32 or int8).
    pub fn checksum(&self) -> u32 {
        match self.int8 {
            true => Int8PolicyFile::parse(&self.bytes).map(|f| f.checksum()),
            false => PolicyFile::parse(&self.bytes).map(|f| f.checksum()),
        }
        .expect("checked at load")
    }

    /// The file's header (its contract).
    pub fn header(&self) -> controller::policy::PolicyHeader {
        match self.int8 {
            true => Int8PolicyFile::parse(&self.bytes).map(|f| *f.header()),
            false => PolicyFile::parse(&self.bytes).map(|f| *f.header()),
        }
        .expect("checked at load")
    }

    /// This policy with its output layer's biases replaced by `signs[i] * PINNED_OUTPUT` (the
    /// layer's weights kept): every action sits at the clip whatever the observation, as after a
    /// corrupted output layer. `signs` has one entry per action; a sign of 0 keeps that bias.
    pub fn with_outputs_pinned(&self, signs: &[f32]) -> Result<Self, SimError> {
        if self.int8 {
            return self.int8_with_outputs_pinned(signs);
        }
        let file = PolicyFile::parse(&self.bytes)?;
        let header = *file.header();
        let n_out = usize::from(header.shape.output);
        if signs.len() != n_out {
            return Err(SimError::Config(format!(
                "{} signs for {n_out} policy outputs",
                signs.len()
            )));
        }
        let mut params = self.params.clone();
        let biases = params.len() - n_out;
        for (b, &sign) in params[biases..].iter_mut().zip(signs) {
            if sign != 0.0 {
                *b = sign.signum() * PINNED_OUTPUT;
            }
        }
        let mut out = vec![0u8; self.bytes.len()];
        let n = controller::policy::encode_policy(&header, &params, &mut out)?;
        out.truncate(n);
        Self::from_bytes(out)
    }

    /// [`Self::with_outputs_pinned`] for an int8 file: its last layer's biases (the f32s just
    /// before its weights, which end at the CRC) rewritten, the CRC sealed again.
    fn int8_with_outputs_pinned(&self, signs: &[f32]) -> Result<Self, SimError> {
        let header = self.header();
        let n_out = usize::from(header.shape.output);
        if signs.len() != n_out {
            return Err(SimError::Config(format!(
                "{} signs for {n_out} policy outputs",
                signs.len()
            )));
        }
        let n_in = usize::from(header.shape.hidden[2]);
        let mut bytes = self.bytes.clone();
        let crc_at = bytes.len() - 4;
        let biases = crc_at - n_out * controller::policy::int8::padded_inputs(n_in) - 4 * n_out;
        for (k, &sign) in signs.iter().enumerate() {
            if sign != 0.0 {
                let at = biases + 4 * k;
                bytes[at..at + 4].copy_from_slice(&(sign.signum() * PINNED_OUTPUT).to_le_bytes());
            }
        }
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&bytes[..crc_at]);
        bytes[crc_at..].copy_from_slice(&crc.to_le_bytes());
        Self::from_bytes(bytes)
    }

    /// The network's tensors in PyTorch's layout, for a forward pass outside the controller (the
    /// Python package's NumPy policy, the ONNX export): [`policy_tensors`] of this file. An int8
    /// file has none (its arithmetic is not a float network's).
    pub fn tensors(&self) -> Result<PolicyTensors, SimError> {
        if self.int8 {
            return Err(SimError::Config(
                "an int8 policy file has no f32 tensors; use the f32 file it was quantised from"
                    .into(),
            ));
        }
        let file = PolicyFile::parse(&self.bytes).expect("checked at load");
        Ok(policy_tensors(&file, &self.params).expect("parameters read from this file"))
    }

    /// The policy, borrowing the parameters.
    pub fn policy(&self) -> Policy<'_> {
        policy_of(&self.bytes, &self.params).expect("checked at load")
    }
}

/// The policy of an f32 file's `bytes` and its `params` (as [`PolicyFile::read_params`] gives
/// them), or of an int8 file's `bytes` alone (its parameters read in place; `params` unused): the
/// two kinds told apart by their magic.
pub fn policy_of<'a>(
    bytes: &'a [u8],
    params: &'a [f32],
) -> Result<Policy<'a>, controller::policy::PolicyError> {
    if Int8PolicyFile::is_int8(bytes) {
        return Policy::from_int8(&Int8PolicyFile::parse(bytes)?);
    }
    Policy::new(&PolicyFile::parse(bytes)?, params)
}

/// The tensors of the policy `file` with parameters `params` (as [`PolicyFile::read_params`] gives
/// them): the normaliser, then per layer the weights unpacked from the controller's panels into
/// `n_out x n_in` row-major, and the biases. `None` if `params` does not hold exactly the header's
/// network.
pub fn policy_tensors(file: &PolicyFile<'_>, params: &[f32]) -> Option<PolicyTensors> {
    let header = *file.header();
    let dims = header.shape.dims();
    let mut rest = params;
    let mut take = |n: usize| {
        let (head, tail) = rest.split_at_checked(n)?;
        rest = tail;
        Some(head.to_vec())
    };
    let normaliser = match header.normaliser {
        true => Some((take(dims[0])?, take(dims[0])?)),
        false => None,
    };
    let mut layers = Vec::with_capacity(dims.len() - 1);
    for d in dims.windows(2) {
        let (n_in, n_out) = (d[0], d[1]);
        let mut weight = vec![0.0; n_in * n_out];
        if !controller::policy::unpack_linear(&take(n_in * n_out)?, n_in, n_out, &mut weight) {
            return None;
        }
        layers.push(LinearTensors {
            n_in,
            n_out,
            weight,
            bias: take(n_out)?,
        });
    }
    rest.is_empty().then_some(PolicyTensors {
        kind: header.action_kind,
        normaliser,
        layers,
    })
}

/// A policy network's tensors ([`policy_tensors`]): `y = W_L elu(... elu(W_1 x + b_1)) + b_L`
/// with `x = (obs - mean) / std` when there is a normaliser.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyTensors {
    /// The policy's kind (its observation and action layout).
    pub kind: controller::layout::ActionKind,
    /// The observation normaliser's `(mean, std)`, `obs_dim` each.
    pub normaliser: Option<(Vec<f32>, Vec<f32>)>,
    /// The linear layers, input first; ELU between them, none after the last.
    pub layers: Vec<LinearTensors>,
}

/// One linear layer: `y = weight x + bias`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearTensors {
    /// Inputs.
    pub n_in: usize,
    /// Outputs.
    pub n_out: usize,
    /// `n_out x n_in`, row-major (PyTorch's `nn.Linear.weight`).
    pub weight: Vec<f32>,
    /// `n_out`.
    pub bias: Vec<f32>,
}

#[cfg(test)]
mod shown_path_tests {
    use super::*;

    #[test]
    fn a_fixture_is_shown_relative_to_the_repository() {
        assert_eq!(
            shown_path(&fixture_policy("student.postcard")),
            "fixtures/policy/student.postcard"
        );
        assert_eq!(
            shown_path(std::path::Path::new("/elsewhere/p.postcard")),
            "/elsewhere/p.postcard"
        );
    }
}
