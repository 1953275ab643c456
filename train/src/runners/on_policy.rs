//! The on-policy loop (rsl_rl's `OnPolicyRunner`): collect `num_steps_per_env` steps from every
//! environment, compute returns, update, log a CSV row, export the policy every `save_interval`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controller::layout::ActionKind;
use controller::policy::{PolicyHeader, encode_policy, encoded_len};
use sim_core::env::{EnvConfig, EpisodeEnd, REWARD_TERMS, VecEnv};
use sim_core::robot::RobotModel;

use crate::TrainError;
use crate::algorithms::{Ppo, UpdateStats};

/// One iteration's figures (one CSV row).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct IterationLog {
    /// Iteration, from 1.
    pub iteration: usize,
    /// Environment steps so far.
    pub samples: u64,
    /// Environment steps per second of this iteration (rollout and update).
    pub samples_per_s: f64,
    /// Time collecting the rollout, s.
    pub rollout_s: f64,
    /// Time in the PPO update, s.
    pub update_s: f64,
    /// Mean reward per step.
    pub mean_step_reward: f32,
    /// Episodes that ended this iteration.
    pub episodes: usize,
    /// Their mean return.
    pub mean_return: f32,
    /// Their mean length, steps.
    pub mean_episode_steps: f32,
    /// Fraction of them that timed out (did not fall).
    pub timeout_fraction: f32,
    /// Mean curriculum level over the environments.
    pub mean_level: f32,
    /// Their mean planar tracking RMS, m/s.
    pub tracking_rms_m_s: f32,
    /// Their mean weighted sum of each reward term, `REWARD_TERMS` order.
    pub terms: [f32; sim_core::env::NUM_REWARD_TERMS],
    /// The update's statistics.
    pub update: UpdateStats,
}

/// The learner's checkpoint in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.postcard";
/// The environments' snapshot in a run folder: the iteration, then [`VecEnv::snapshot`].
pub const ENVS_FILE: &str = "envs.postcard";

/// Where a resumed run's environments come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResumeEnvs {
    /// Restored from the run's snapshot: the run continues bit for bit.
    Exact,
    /// New environments: the learner continues, on other episodes.
    Fresh,
}

fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

/// What a run's checkpoint holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct RunnerCheckpoint {
    ppo: crate::algorithms::PpoCheckpoint,
    iteration: usize,
    samples: u64,
}

/// Re-exports the teacher of a runner checkpoint as a policy file of `kind` in this build's format,
/// without training (for a checkpoint written by an older build whose policy file format changed).
pub fn export_checkpoint(path: &Path, kind: ActionKind) -> Result<Vec<u8>, TrainError> {
    let bytes = std::fs::read(path).map_err(TrainError::io(path))?;
    let c: RunnerCheckpoint =
        postcard::from_bytes(&bytes).map_err(|e| TrainError::malformed(path, e))?;
    let mean = c
        .ppo
        .actor
        .to_mlp()
        .ok_or_else(|| TrainError::malformed(path, "inconsistent checkpoint"))?;
    export_mlp(&mean, kind).map_err(TrainError::policy(path))
}

/// A PPO learner on the simulator.
pub struct OnPolicyRunner {
    /// The environments.
    pub env: VecEnv,
    /// The learner.
    pub ppo: Ppo,
    kind: ActionKind,
    samples: u64,
    iteration: usize,
}

/// The policy file of a teacher: the actor's mean network in the controller's format.
pub fn export_teacher(
    ppo: &Ppo,
    kind: ActionKind,
) -> Result<Vec<u8>, controller::policy::PolicyError> {
    export_mlp(&ppo.actor.mean, kind)
}

/// The policy file of `mlp` as a `kind` policy (its shape must be the controller's for that kind).
pub fn export_mlp(
    mlp: &crate::modules::Mlp,
    kind: ActionKind,
) -> Result<Vec<u8>, controller::policy::PolicyError> {
    let header = PolicyHeader::for_kind(kind, false);
    let params = mlp.export_params();
    let mut bytes = vec![0u8; encoded_len(&header)?];
    let n = encode_policy(&header, &params, &mut bytes)?;
    bytes.truncate(n);
    Ok(bytes)
}

impl OnPolicyRunner {
    /// A runner over `env` with `ppo`.
    pub fn new(env: VecEnv, ppo: Ppo) -> Self {
        let kind = env.config().kind;
        Self {
            env,
            ppo,
            kind,
            samples: 0,
            iteration: 0,
        }
    }

    /// One iteration.
    pub fn iterate(&mut self) -> IterationLog {
        let started = Instant::now();
        let n = self.env.num_envs();
        let mut reward_sum = 0.0;
        let mut ends: Vec<EpisodeEnd> = Vec::new();
        for _ in 0..self.ppo.cfg.num_steps_per_env {
            let actions = self.ppo.act(self.env.observations());
            let r = self.env.step(&actions);
            reward_sum += r.rewards.iter().sum::<f32>();
            self.ppo.process_env_step(&r.rewards, &r.dones, &r.timeouts);
            ends.extend(r.episodes);
        }
        let rollout_s = started.elapsed().as_secs_f64();
        let obs = self.env.observations().to_vec();
        self.ppo.compute_returns(&obs);
        let update = self.ppo.update();
        let update_s = started.elapsed().as_secs_f64() - rollout_s;
        let steps = (n * self.ppo.cfg.num_steps_per_env) as u64;
        self.samples += steps;
        self.iteration += 1;
        let mean = |f: &dyn Fn(&EpisodeEnd) -> f32| {
            if ends.is_empty() {
                0.0
            } else {
                ends.iter().map(f).sum::<f32>() / ends.len() as f32
            }
        };
        let levels = self.env.levels();
        IterationLog {
            iteration: self.iteration,
            samples: self.samples,
            samples_per_s: steps as f64 / started.elapsed().as_secs_f64(),
            rollout_s,
            update_s,
            mean_step_reward: reward_sum / steps as f32,
            episodes: ends.len(),
            mean_return: mean(&|e| e.return_),
            mean_episode_steps: mean(&|e| e.steps as f32),
            timeout_fraction: mean(&|e| if e.timed_out() { 1.0 } else { 0.0 }),
            mean_level: levels.iter().sum::<u32>() as f32 / levels.len() as f32,
            tracking_rms_m_s: mean(&|e| e.tracking_rms_m_s),
            terms: core::array::from_fn(|k| mean(&|e| e.terms[k])),
            update,
        }
    }

    /// Writes the run's state into `dir`: the learner to `checkpoint.postcard` (networks, log std,
    /// Adam, counters: small) and the environments to `envs.postcard` (every world, RNG and
    /// episode: tens of MB), each through a temporary file and a rename, so a run killed while
    /// saving keeps its previous pair.
    pub fn save_checkpoint(&self, dir: &Path) -> std::io::Result<()> {
        let c = RunnerCheckpoint {
            ppo: self.ppo.checkpoint(),
            iteration: self.iteration,
            samples: self.samples,
        };
        let mut envs = postcard::to_allocvec(&(self.iteration as u64))
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        envs.extend(
            self.env
                .snapshot()
                .map_err(|e| std::io::Error::other(e.to_string()))?,
        );
        write_atomically(&dir.join(ENVS_FILE), &envs)?;
        let bytes = postcard::to_allocvec(&c).map_err(|e| std::io::Error::other(e.to_string()))?;
        write_atomically(&dir.join(CHECKPOINT_FILE), &bytes)
    }

    /// Continues the run saved in `dir` by [`Self::save_checkpoint`]. With `envs = Exact` the
    /// environments are restored from the snapshot too, so the run goes on bit for bit as if it had
    /// never stopped (`cfg` must then be the run's own environment settings); `Fresh` starts new
    /// environments from `cfg` (after a change to the environment, or from a checkpoint without its
    /// snapshot), which continues the learning but not the same trajectory.
    pub fn resume(
        model: RobotModel,
        cfg: EnvConfig,
        dir: &Path,
        envs: ResumeEnvs,
    ) -> Result<Self, TrainError> {
        let path = dir.join(CHECKPOINT_FILE);
        let bytes = std::fs::read(&path).map_err(TrainError::io(&path))?;
        let c: RunnerCheckpoint =
            postcard::from_bytes(&bytes).map_err(|e| TrainError::malformed(&path, e))?;
        let env = match envs {
            ResumeEnvs::Fresh => VecEnv::new(model, cfg),
            ResumeEnvs::Exact => {
                let path = dir.join(ENVS_FILE);
                let hint = "(or resume with fresh environments)";
                let bytes = std::fs::read(&path)
                    .map_err(|e| TrainError::malformed(&path, format!("{e} {hint}")))?;
                let (iteration, snapshot) = postcard::take_from_bytes::<u64>(&bytes)
                    .map_err(|e| TrainError::malformed(&path, e))?;
                if iteration != c.iteration as u64 {
                    return Err(TrainError::Mismatch(format!(
                        "{} is from iteration {iteration}, the checkpoint from {} {hint}",
                        path.display(),
                        c.iteration
                    )));
                }
                VecEnv::from_snapshot(model, cfg, snapshot)
                    .map_err(|e| TrainError::malformed(&path, format!("{e} {hint}")))?
            }
        };
        let ppo = Ppo::restore(&c.ppo, env.num_envs())
            .ok_or_else(|| TrainError::malformed(&path, "inconsistent checkpoint"))?;
        if ppo.storage.obs_dim != env.obs_dim() || ppo.storage.action_dim != env.action_dim() {
            return Err(TrainError::Mismatch(format!(
                "{}: checkpoint made for another environment",
                path.display()
            )));
        }
        let kind = env.config().kind;
        Ok(Self {
            env,
            ppo,
            kind,
            samples: c.samples,
            iteration: c.iteration,
        })
    }

    /// Iterations done.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// Writes the teacher's policy file to `path`.
    pub fn export(&self, path: &Path) -> std::io::Result<()> {
        let bytes = export_teacher(&self.ppo, self.kind)
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        std::fs::write(path, bytes)
    }

    /// [`Self::learn`] for `iterations`, the first `critic_warmup` of which train the critic only
    /// ([`Ppo::actor_frozen`]): `train ppo --critic-warmup`. The warm-up is not in the checkpoint,
    /// so a run stopped during it resumes exactly with the warm-up iterations it had left.
    pub fn learn_with_critic_warmup(
        &mut self,
        critic_warmup: usize,
        iterations: usize,
        save_interval: usize,
        dir: &Path,
        mut on_iteration: impl FnMut(&IterationLog),
    ) -> std::io::Result<PathBuf> {
        let warmup = critic_warmup.min(iterations);
        let mut policy = dir.join("policy.postcard");
        if warmup > 0 {
            self.ppo.actor_frozen = true;
            let frozen = self.learn(warmup, save_interval, dir, &mut on_iteration);
            self.ppo.actor_frozen = false;
            policy = frozen?;
        }
        if iterations > warmup {
            policy = self.learn(iterations - warmup, save_interval, dir, &mut on_iteration)?;
        }
        Ok(policy)
    }

    /// Runs `iterations`, appending a CSV row per iteration to `dir/log.csv` and exporting
    /// `dir/policy.postcard` every `save_interval` iterations and at the end, with a copy in
    /// `dir/snapshots/policy-<iteration>.postcard` (the last iteration is not always the best one:
    /// `train eval` picks among them).
    pub fn learn(
        &mut self,
        iterations: usize,
        save_interval: usize,
        dir: &Path,
        mut on_iteration: impl FnMut(&IterationLog),
    ) -> std::io::Result<PathBuf> {
        std::fs::create_dir_all(dir)?;
        let log_path = dir.join("log.csv");
        let mut header = String::from(
            "iteration,samples,samples_per_s,rollout_s,update_s,mean_step_reward,episodes,mean_return,mean_episode_steps,timeout_fraction,mean_level,tracking_rms_m_s,value_loss,surrogate_loss,entropy,kl,learning_rate,action_std",
        );
        for t in REWARD_TERMS {
            header.push(',');
            header.push_str(t);
        }
        // A resumed run keeps the rows up to its checkpoint; those after it were logged by the
        // stopped run after its last save, and this run computes them again.
        let (earlier, earlier_header) = match std::fs::read_to_string(&log_path) {
            Ok(text) if self.iteration > 0 => (
                rows_up_to(&text, self.iteration),
                text.lines().next().unwrap_or_default().to_string(),
            ),
            _ => (Vec::new(), String::new()),
        };
        let mut log = std::fs::File::create(&log_path)?;
        writeln!(log, "{header}")?;
        for row in &earlier {
            writeln!(log, "{}", widened(row, &earlier_header, &header))?;
        }
        let policy = dir.join("policy.postcard");
        let mut history: Vec<IterationLog> = earlier
            .iter()
            .filter_map(|r| plotted(&earlier_header, r))
            .collect();
        for i in 0..iterations {
            let it = self.iterate();
            let u = &it.update;
            let mut row = format!(
                "{},{},{:.1},{:.3},{:.3},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                it.iteration,
                it.samples,
                it.samples_per_s,
                it.rollout_s,
                it.update_s,
                it.mean_step_reward,
                it.episodes,
                it.mean_return,
                it.mean_episode_steps,
                it.timeout_fraction,
                it.mean_level,
                it.tracking_rms_m_s,
                u.value_loss,
                u.surrogate_loss,
                u.entropy,
                u.kl,
                u.learning_rate,
                u.action_std
            );
            for t in it.terms {
                row.push_str(&format!(",{t}"));
            }
            writeln!(log, "{row}")?;
            log.flush()?;
            on_iteration(&it);
            history.push(it);
            if (i + 1) % save_interval.max(1) == 0 || i + 1 == iterations {
                self.export(&policy)?;
                let snapshots = dir.join("snapshots");
                std::fs::create_dir_all(&snapshots)?;
                std::fs::copy(
                    &policy,
                    snapshots.join(format!("policy-{:05}.postcard", self.iteration)),
                )?;
                self.save_checkpoint(dir)?;
                plot_history(dir, &history)?;
            }
        }
        Ok(policy)
    }
}

/// The data rows of a `log.csv` text whose iteration is at most `last`.
fn rows_up_to(text: &str, last: usize) -> Vec<String> {
    text.lines()
        .skip(1)
        .filter(|row| {
            row.split(',')
                .next()
                .and_then(|i| i.parse::<usize>().ok())
                .is_some_and(|i| i <= last)
        })
        .map(str::to_string)
        .collect()
}

/// `row` of a log whose header was `old`, under the header `new`: a log written before columns
/// joined the end of the header (the reward's `termination`) keeps its rows, those columns empty.
fn widened(row: &str, old: &str, new: &str) -> String {
    match new.strip_prefix(old) {
        Some(added) if !old.is_empty() => {
            format!("{row}{}", ",".repeat(added.matches(',').count()))
        }
        _ => row.to_string(),
    }
}

/// The plotted figures of a `log.csv` row (`header` names its columns); `None` if malformed.
fn plotted(header: &str, row: &str) -> Option<IterationLog> {
    let value = |name: &str| -> Option<f32> {
        let column = header.split(',').position(|h| h == name)?;
        row.split(',').nth(column)?.parse().ok()
    };
    Some(IterationLog {
        iteration: row.split(',').next()?.parse().ok()?,
        mean_step_reward: value("mean_step_reward")?,
        mean_return: value("mean_return")?,
        mean_level: value("mean_level")?,
        tracking_rms_m_s: value("tracking_rms_m_s")?,
        ..IterationLog::default()
    })
}

/// Writes a supervised fit's `(round, epoch)` log as `<name>_log.csv` and `<name>_loss.svg` in
/// `dir` (distillation, warm start).
pub fn write_fit_log(
    dir: &Path,
    name: &str,
    title: &str,
    logs: &[(usize, crate::algorithms::EpochLog)],
) -> std::io::Result<()> {
    let mut log = String::from("round,epoch,train_loss,validation_loss\n");
    for (round, l) in logs {
        log.push_str(&format!(
            "{round},{},{},{}\n",
            l.epoch, l.train_loss, l.validation_loss
        ));
    }
    std::fs::write(dir.join(format!("{name}_log.csv")), log)?;
    let curve = |f: &dyn Fn(&crate::algorithms::EpochLog) -> f32| {
        logs.iter()
            .map(|(_, l)| (l.epoch as f64, f(l) as f64))
            .collect::<Vec<_>>()
    };
    sim_plot::line_plot(
        &dir.join(format!("{name}_loss.svg")),
        title,
        "epoch",
        "loss",
        &[
            ("train".into(), curve(&|l| l.train_loss)),
            ("validation".into(), curve(&|l| l.validation_loss)),
        ],
    )
    .map_err(|e| std::io::Error::other(e.to_string()))
}

/// `reward.svg` (mean reward per step and per episode) and `curriculum.svg` (mean level, tracking RMS).
pub fn plot_history(dir: &Path, history: &[IterationLog]) -> std::io::Result<()> {
    let series = |f: &dyn Fn(&IterationLog) -> f32| {
        history
            .iter()
            .map(|h| (h.iteration as f64, f(h) as f64))
            .collect::<Vec<_>>()
    };
    let plot = |name: &str, title: &str, y: &str, s: Vec<(String, Vec<(f64, f64)>)>| {
        sim_plot::line_plot(&dir.join(name), title, "iteration", y, &s)
            .map_err(|e| std::io::Error::other(e.to_string()))
    };
    plot(
        "reward.svg",
        "Reward",
        "reward",
        vec![
            (
                "per step x 50".into(),
                series(&|h| 50.0 * h.mean_step_reward),
            ),
            ("per finished episode".into(), series(&|h| h.mean_return)),
        ],
    )?;
    plot(
        "curriculum.svg",
        "Curriculum and tracking",
        "level / m/s",
        vec![
            ("mean terrain level".into(), series(&|h| h.mean_level)),
            ("tracking RMS [m/s]".into(), series(&|h| h.tracking_rms_m_s)),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::widened;

    #[test]
    fn an_older_log_gains_empty_columns() {
        let (old, new) = ("iteration,a,b", "iteration,a,b,c,d");
        assert_eq!(widened("7,1,2", old, new), "7,1,2,,");
        assert_eq!(widened("7,1,2,3,4", new, new), "7,1,2,3,4");
        assert_eq!(widened("7,1", "iteration,x", new), "7,1");
    }
}
