//! Mode-conditioned policy distillation (paper section 4.5, REFERENCE 7.2): teacher data in the
//! student's observation layout (mode one-hot appended) and 20-d action space, and supervised training
//! of the student with the fixed-sigma KL loss, `0.5 mean (mu_student - a_teacher)^2` (sigma = 1).

use controller::layout::{ActionKind, STUDENT_ACTION_DIM, STUDENT_OBS_DIM};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use sim_core::env::EnvConfig;

use crate::modules::{Adam, Batch, Mlp, MlpGrads, MlpTape, MlpWorkspace};

/// Observation/label pairs, row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    /// Input width.
    pub obs_dim: usize,
    /// Label width.
    pub act_dim: usize,
    /// Inputs, `len x obs_dim`.
    pub obs: Vec<f32>,
    /// Labels, `len x act_dim`.
    pub act: Vec<f32>,
}

impl Dataset {
    /// An empty set for the student (260 in, 20 out).
    pub fn student() -> Self {
        Self {
            obs_dim: STUDENT_OBS_DIM,
            act_dim: STUDENT_ACTION_DIM,
            ..Default::default()
        }
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.obs.len() / self.obs_dim.max(1)
    }
    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }
    /// Appends `other`.
    pub fn extend(&mut self, other: &Dataset) {
        self.obs.extend_from_slice(&other.obs);
        self.act.extend_from_slice(&other.act);
    }
}

/// The training environments of a `kind` teacher's mode (walking, or else wheeled), spread over all
/// ten levels: where a teacher labels the student's rows of its mode
/// ([`super::collect_student_rows`]).
pub fn teacher_env_config(kind: ActionKind, num_envs: usize, seed: u64) -> EnvConfig {
    match kind {
        ActionKind::Walking => EnvConfig::walking(num_envs, seed),
        _ => EnvConfig::wheeled(num_envs, seed),
    }
    .at_every_level()
}

/// Distillation settings (REFERENCE 7.2).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DistillConfig {
    /// Adam learning rate (3e-4).
    pub learning_rate: f32,
    /// Mini-batch size (10,000).
    pub batch_size: usize,
    /// Most epochs.
    pub max_epochs: usize,
    /// Stop after this many epochs without a better validation loss.
    pub patience: usize,
    /// Fraction of the data held out for validation.
    pub validation_fraction: f32,
    /// Student hidden sizes (512, 256, 128: the controller's compiled student).
    pub hidden: Vec<usize>,
    /// Seed of initialisation, split and shuffling.
    pub seed: u64,
}

impl Default for DistillConfig {
    fn default() -> Self {
        Self {
            learning_rate: 3e-4,
            batch_size: 10_000,
            max_epochs: 5000,
            patience: 20,
            validation_fraction: 0.05,
            hidden: vec![512, 256, 128],
            seed: 42,
        }
    }
}

/// One epoch's losses.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EpochLog {
    /// Epoch, from 1.
    pub epoch: usize,
    /// Mean training loss.
    pub train_loss: f32,
    /// Validation loss.
    pub validation_loss: f32,
}

/// The student and its optimiser.
pub struct Distiller {
    /// Settings.
    pub cfg: DistillConfig,
    /// The student network (its mean; sigma is fixed at 1).
    pub student: Mlp,
    adam: Adam,
    rng: ChaCha8Rng,
    work: Workspace,
}

/// One mini-batch's buffers, kept between mini-batches so that an epoch does not allocate.
#[derive(Default)]
struct Workspace {
    x: Batch,
    target: Batch,
    y: Batch,
    d_y: Batch,
    tape: MlpTape,
    backward: MlpWorkspace,
    grads: Option<MlpGrads>,
    order: Vec<usize>,
}

/// `0.5 mean((y - t)^2)`, with its gradient with respect to `y` written to `d_y`.
fn loss_and_grad(y: &Batch, t: &Batch, d_y: &mut Batch) -> f32 {
    d_y.reshape(y.rows(), y.cols());
    let n = y.as_slice().len() as f32;
    let mut sum_sq = 0.0;
    for ((d, y), t) in d_y
        .as_mut_slice()
        .iter_mut()
        .zip(y.as_slice())
        .zip(t.as_slice())
    {
        let e = y - t;
        sum_sq += e * e;
        *d = e / n;
    }
    0.5 * sum_sq / n
}

impl Distiller {
    /// A fresh student for `obs_dim -> act_dim`.
    pub fn new(obs_dim: usize, act_dim: usize, cfg: DistillConfig) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let dims = [&[obs_dim][..], &cfg.hidden, &[act_dim][..]].concat();
        let student = Mlp::new(&dims, 1.0, &mut rng);
        let adam = Adam::new(&student.param_lengths(), cfg.learning_rate);
        Self {
            cfg,
            student,
            adam,
            rng,
            work: Workspace::default(),
        }
    }

    /// Loss over `idx` without training.
    pub fn loss(&mut self, data: &Dataset, idx: &[usize]) -> f32 {
        let mut total = 0.0;
        let w = &mut self.work;
        for chunk in idx.chunks(self.cfg.batch_size.max(1)) {
            w.x.gather(&data.obs, data.obs_dim, chunk);
            w.target.gather(&data.act, data.act_dim, chunk);
            self.student.forward_into(&w.x, &mut w.tape, &mut w.y);
            total += loss_and_grad(&w.y, &w.target, &mut w.d_y) * chunk.len() as f32;
        }
        total / idx.len().max(1) as f32
    }

    /// One shuffled pass over `idx`; returns the mean training loss.
    pub fn train_epoch(&mut self, data: &Dataset, idx: &[usize]) -> f32 {
        let w = &mut self.work;
        w.order.clear();
        w.order.extend_from_slice(idx);
        w.order.shuffle(&mut self.rng);
        let order = std::mem::take(&mut w.order);
        let mut total = 0.0;
        let grads = w
            .grads
            .get_or_insert_with(|| MlpGrads::zeros_like(&self.student));
        for chunk in order.chunks(self.cfg.batch_size.max(1)) {
            w.x.gather(&data.obs, data.obs_dim, chunk);
            w.target.gather(&data.act, data.act_dim, chunk);
            self.student.forward_into(&w.x, &mut w.tape, &mut w.y);
            let loss = loss_and_grad(&w.y, &w.target, &mut w.d_y);
            total += loss * chunk.len() as f32;
            self.student
                .backward_into(&w.x, &w.tape, &w.d_y, &mut w.backward, grads);
            let mut params = self.student.param_slices_mut();
            self.adam.step(&mut params, &grads.slices());
        }
        let mean = total / order.len().max(1) as f32;
        w.order = order;
        mean
    }

    /// Trains until the validation loss has not improved for `patience` epochs or `max_epochs`;
    /// keeps the best student. Calls `on_epoch` after each epoch.
    pub fn fit(&mut self, data: &Dataset, mut on_epoch: impl FnMut(&EpochLog)) -> Vec<EpochLog> {
        let mut idx: Vec<usize> = (0..data.len()).collect();
        idx.shuffle(&mut self.rng);
        let n_val = ((data.len() as f32 * self.cfg.validation_fraction) as usize)
            .clamp(1, data.len().saturating_sub(1).max(1));
        let (val, train) = idx.split_at(n_val);
        let (val, train) = (val.to_vec(), train.to_vec());
        let mut best = (f32::INFINITY, self.student.clone());
        let mut since_best = 0;
        let mut logs = Vec::new();
        for epoch in 1..=self.cfg.max_epochs {
            let train_loss = self.train_epoch(data, &train);
            let validation_loss = self.loss(data, &val);
            let log = EpochLog {
                epoch,
                train_loss,
                validation_loss,
            };
            on_epoch(&log);
            logs.push(log);
            if validation_loss < best.0 {
                best = (validation_loss, self.student.clone());
                since_best = 0;
            } else {
                since_best += 1;
                if since_best >= self.cfg.patience {
                    break;
                }
            }
        }
        self.student = best.1;
        logs
    }

    /// [`Self::fit`] on `data`, then `rounds` DAgger rounds: each adds the rows `more(round,
    /// student)` collects (with the current student driving) and trains on for at most
    /// `round_epochs`. Returns `(round, log)` with epochs counted across the rounds.
    pub fn fit_with_rounds<E>(
        &mut self,
        data: &mut Dataset,
        rounds: usize,
        round_epochs: usize,
        mut more: impl FnMut(usize, &Mlp) -> Result<Dataset, E>,
        mut on_epoch: impl FnMut(usize, &EpochLog),
    ) -> Result<Vec<(usize, EpochLog)>, E> {
        let mut logs: Vec<(usize, EpochLog)> = self
            .fit(data, |l| on_epoch(0, l))
            .into_iter()
            .map(|l| (0, l))
            .collect();
        for round in 1..=rounds {
            data.extend(&more(round, &self.student)?);
            self.cfg.max_epochs = round_epochs;
            let offset = logs.last().map_or(0, |(_, l)| l.epoch);
            for mut l in self.fit(data, |l| on_epoch(round, l)) {
                l.epoch += offset;
                logs.push((round, l));
            }
        }
        Ok(logs)
    }
}
