//! Environment snapshots: every environment's whole state (physics, controller pipeline, RNG,
//! command, curriculum, episode counters) in postcard, so a training run resumed from its checkpoint
//! steps on bit for bit as if it had never stopped.
//!
//! The snapshot is tied to the environment configuration and the robot model it was taken under:
//! restoring it under others is an error, not a silent mix. Layout: a [`SnapshotHeader`], then the
//! environments, each encoded on its own (in parallel).

use rayon::prelude::*;

use super::vec_env::{Env, EnvConfig, VecEnv};
use crate::SimError;
use crate::robot::RobotModel;

/// Format of the snapshot; bumped whenever the state it holds changes shape.
const SNAPSHOT_VERSION: u32 = 1;

/// What a snapshot was taken under.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct SnapshotHeader {
    version: u32,
    /// `{:?}` of the [`EnvConfig`]: every setting, floats in their shortest exact form.
    config: String,
    /// FNV-1a of `{:?}` of the [`RobotModel`].
    model: u64,
    num_envs: u32,
}

fn header(model: &RobotModel, cfg: &EnvConfig, num_envs: usize) -> SnapshotHeader {
    SnapshotHeader {
        version: SNAPSHOT_VERSION,
        config: format!("{cfg:?}"),
        model: crate::fingerprint::fnv1a(format!("{model:?}").into_bytes()),
        num_envs: num_envs as u32,
    }
}

impl VecEnv {
    /// Every environment's state, to continue later with [`VecEnv::from_snapshot`]. Take it between
    /// steps. About 0.1-0.3 MB per environment (the tile's height field dominates).
    pub fn snapshot(&self) -> Result<Vec<u8>, SimError> {
        let err = |e: postcard::Error| SimError::Snapshot(e.to_string());
        let envs: Vec<Vec<u8>> = self
            .envs
            .par_iter()
            .map(postcard::to_allocvec)
            .collect::<Result<_, _>>()
            .map_err(err)?;
        let mut bytes =
            postcard::to_allocvec(&header(&self.model, &self.cfg, self.envs.len())).map_err(err)?;
        bytes.extend(postcard::to_allocvec(&envs).map_err(err)?);
        Ok(bytes)
    }

    /// The environments of `snapshot`, which must have been taken under `model` and `cfg` (the same
    /// settings, seed and number of environments); their next step is the one the snapshotted
    /// environments would have taken.
    pub fn from_snapshot(
        model: RobotModel,
        cfg: EnvConfig,
        snapshot: &[u8],
    ) -> Result<Self, SimError> {
        let bad = |what: &str| SimError::Snapshot(what.to_string());
        let (found, rest) = postcard::take_from_bytes::<SnapshotHeader>(snapshot)
            .map_err(|e| SimError::Snapshot(format!("unreadable header: {e}")))?;
        let expected = header(&model, &cfg, cfg.num_envs);
        if found.version != expected.version {
            return Err(SimError::Snapshot(format!(
                "format version {}, this build reads {}",
                found.version, expected.version
            )));
        }
        if found.num_envs != expected.num_envs {
            return Err(SimError::Snapshot(format!(
                "taken with {} environments, {} asked for",
                found.num_envs, expected.num_envs
            )));
        }
        if found.model != expected.model {
            return Err(bad("taken with another robot model (URDF)"));
        }
        if found.config != expected.config {
            return Err(bad(
                "taken under another environment configuration (mode, seed or settings)",
            ));
        }
        let encoded: Vec<Vec<u8>> = postcard::from_bytes(rest)
            .map_err(|e| SimError::Snapshot(format!("unreadable environments: {e}")))?;
        if encoded.len() != cfg.num_envs {
            return Err(bad("environment count does not match its header"));
        }
        let envs: Vec<Env> = encoded
            .par_iter()
            .map(|b| postcard::from_bytes(b))
            .collect::<Result<_, _>>()
            .map_err(|e| SimError::Snapshot(format!("unreadable environment: {e}")))?;
        if envs.iter().enumerate().any(|(i, e)| e.index != i) {
            return Err(bad("environments out of order"));
        }
        Ok(Self::from_parts(model, cfg, envs))
    }
}
