//! `cargo run --release -p train -- ppo --mode wheeled`: train a teacher with PPO in the simulator.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use sim::env::{EnvConfig, VecEnv};
use sim::robot::{RobotModel, default_urdf_path};
use train::algorithms::{Ppo, PpoConfig};
use train::config::TrainConfig;
use train::runners::{CHECKPOINT_FILE, OnPolicyRunner, ResumeEnvs};

#[derive(Parser, Debug)]
#[command(
    name = "train",
    about = "PPO teachers and mode-conditioned distillation for the tqw controller"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Mode {
    Walking,
    Wheeled,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Distil a walking and a wheeled teacher into the mode-conditioned student.
    Distill {
        /// Walking teacher policy file.
        #[arg(long, required_unless_present = "walking_expert")]
        walking: Option<PathBuf>,
        /// Label the walking states with the model-based walking expert (`sim::walking_expert`,
        /// privileged), the source the walking teacher was cloned from, instead of a walking teacher.
        #[arg(long, conflicts_with = "walking")]
        walking_expert: bool,
        /// With `--walking-expert`: its terrain refinements to switch off.
        #[command(flatten)]
        expert: train::expert::ExpertOptions,
        /// With `--walking-expert`: collect the walking rows on these sub-terrains, environment `i`
        /// on the `i % n`-th (repeat one to weight it; default: the six training sub-terrains once
        /// each).
        #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., requires = "walking_expert")]
        walking_terrains: Vec<sim::terrain::SubTerrain>,
        /// With `--walking-expert`: the walking sub-terrains' parameter ranges (`both`: the
        /// training's and the long course's taller stairs in one curriculum).
        #[arg(long, value_enum, default_value = "rough", requires = "walking_expert")]
        walking_terrain_set: sim::terrain::TerrainSetName,
        /// With `--walking-expert`: also collect as many walking rows again at levels `LO..=HI`
        /// only (on `--walking-hard-terrains`), in the first collection and in every DAgger round:
        /// more of the data where the clone departs from the expert, the long course's tallest
        /// stairs (`--walking-hard-levels 7 9`).
        #[arg(long, num_args = 2, value_names = ["LO", "HI"], requires = "walking_expert")]
        walking_hard_levels: Option<Vec<u32>>,
        /// The sub-terrains of `--walking-hard-levels`' rows (default: `--walking-terrains`').
        #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., requires = "walking_hard_levels")]
        walking_hard_terrains: Vec<sim::terrain::SubTerrain>,
        /// Wheeled teacher policy file.
        #[arg(long)]
        wheeled: PathBuf,
        /// The fastest forward command of the wheeled collections, m/s (default: the reference's
        /// 1.0; the shipped student is distilled to the long course's accelerated 1.5, as its
        /// wheeled teacher was cloned: `warm-start --max-forward-speed`).
        #[arg(long = "wheeled-max-forward-speed", value_name = "M_S")]
        wheeled_max_forward_speed_m_s: Option<f32>,
        /// Environments per teacher during collection.
        #[arg(long, default_value_t = 128)]
        envs: usize,
        /// Ticks per environment during collection (samples per mode = envs x steps).
        #[arg(long, default_value_t = 500)]
        steps: usize,
        /// Most epochs.
        #[arg(long, default_value_t = 500)]
        epochs: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// DAgger rounds after the first fit: the student drives (teachers label), the rows join the
        /// data set and the student trains on.
        #[arg(long, default_value_t = 0)]
        dagger_rounds: usize,
        /// Most epochs of each DAgger round's training.
        #[arg(long, default_value_t = 50)]
        dagger_epochs: usize,
        /// Start from this student policy file instead of a random network (its weights; Adam
        /// starts afresh): continue a distillation with new data and more DAgger rounds. Give it a
        /// lower learning rate than a fresh student's (`--set distill.learning_rate=1e-4`): Adam's
        /// first steps move every weight by about one learning rate, and at 3e-4 they took the
        /// shipped student's loss from 0.0015 to 0.007 on new data.
        #[arg(long)]
        init: Option<PathBuf>,
        /// Output folder (student.postcard, distill_log.csv).
        #[arg(long, default_value = "runs/distill")]
        out: PathBuf,
        /// TOML config file (sections `[ppo]`, `[distill]`; every key optional, see train/configs/).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override one config value, `section.key=value` (TOML value); repeatable.
        #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
        set: Vec<String>,
    },
    /// Start a teacher by cloning a model-based expert (`--mode wheeled`: the analytic
    /// four-wheel-steering driver of REFERENCE 3.2 with a slope posture; `--mode walking`: the
    /// walking expert), then write it as a PPO run at iteration 0 for `ppo --mode <mode> --resume`.
    WarmStart {
        #[command(flatten)]
        warm: train::runners::WarmStart,
        /// Output folder: the PPO run (checkpoint.postcard, envs.postcard, policy.postcard) and
        /// warm_start_log.csv.
        #[arg(long, default_value = "runs/wheeled-warm-start")]
        out: PathBuf,
        /// TOML config file (`[ppo]` for the networks and the fine-tune, `[distill]` for the fit).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override one config value, `section.key=value` (TOML value); repeatable.
        #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
        set: Vec<String>,
    },
    /// The paper's Table 4: the shipped walking and wheeled teachers and the student in each mode,
    /// evaluated on the same seeds; reward sums, tracking and falls beside the paper's figures.
    /// Writes table4.md, table4.json and report.md (default folder runs/table4).
    Table4 {
        /// Episodes per policy and mode.
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Seed.
        #[arg(long, default_value_t = 1000)]
        seed: u64,
        /// Walking teacher (default: fixtures/policy/walking.postcard).
        #[arg(long)]
        walking: Option<PathBuf>,
        /// Wheeled teacher (default: fixtures/policy/wheeled.postcard).
        #[arg(long)]
        wheeled: Option<PathBuf>,
        /// Student (default: fixtures/policy/student.postcard).
        #[arg(long)]
        student: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "runs/table4")]
        out: PathBuf,
    },
    /// Evaluate a policy file over seeded episodes (controller inference, noise and disturbances on).
    Eval {
        /// Policy file.
        #[arg(long, required_unless_present_any = ["analytic_wheeled", "walking_expert"])]
        policy: Option<PathBuf>,
        /// Evaluate the analytic wheeled driver (four-wheel steering with a slope posture, the warm
        /// start's baseline) instead of a policy file.
        #[arg(long, conflicts_with_all = ["policy", "walking_expert"])]
        analytic_wheeled: bool,
        /// Evaluate the model-based walking expert (a trot with forces folded into the targets and
        /// footholds on the terrain; privileged) instead of a policy file.
        #[arg(long, conflicts_with = "policy")]
        walking_expert: bool,
        /// Episodes (one environment each).
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Mode for a student policy (teachers use their own).
        #[arg(long, value_enum, default_value = "wheeled")]
        mode: Mode,
        /// Seed.
        #[arg(long, default_value_t = 1000)]
        seed: u64,
        /// Narrowings for a diagnosis.
        #[command(flatten)]
        diagnosis: train::eval::Diagnosis,
    },
    /// Print rollout samples/s, the PPO update time for the reference batch, and the student's
    /// forward+backward samples/s.
    Bench {
        /// Environment counts of the end-to-end walking PPO figures.
        #[arg(long, value_delimiter = ',', default_values_t = [256, 1024])]
        envs: Vec<usize>,
        /// PPO iterations per environment count (the first is a warm-up, not counted).
        #[arg(long, default_value_t = 3)]
        iterations: usize,
        /// Transitions in the timed update (the reference: 2048 x 24).
        #[arg(long, default_value_t = 49_152)]
        update_samples: usize,
        /// Repetitions of the update and distillation figures (medians are printed).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Walking PPO run whose checkpoint drives the end-to-end figures.
        #[arg(long, default_value = "train/logs/walking-ws-clock-d0")]
        policy_run: PathBuf,
    },
    /// Export the teacher of a PPO checkpoint as a policy file (no training).
    Export {
        /// Runner checkpoint (`checkpoint.postcard` of a `ppo` run).
        #[arg(long)]
        checkpoint: PathBuf,
        /// Which teacher it is.
        #[arg(long, value_enum)]
        mode: Mode,
        /// Output policy file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write the provenance JSON of a policy file from its run folder and evaluations.
    Provenance {
        /// The policy file described.
        #[arg(long)]
        policy: PathBuf,
        /// Its run folder (log.csv or distill_log.csv, config.toml).
        #[arg(long)]
        run: PathBuf,
        /// The command that reproduces it.
        #[arg(long)]
        command: String,
        /// `train eval` JSON files to include; repeatable.
        #[arg(long)]
        eval: Vec<PathBuf>,
        /// Output JSON file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Train a teacher with PPO.
    Ppo(PpoArgs),
}

/// `train ppo`'s options.
#[derive(clap::Args, Debug)]
struct PpoArgs {
    /// Which teacher.
    #[arg(long, value_enum)]
    mode: Mode,
    /// Parallel environments.
    #[arg(long, default_value_t = 128)]
    envs: usize,
    /// PPO iterations.
    #[arg(long, default_value_t = 300)]
    iterations: usize,
    /// Export the policy every this many iterations.
    #[arg(long, default_value_t = 50)]
    save_interval: usize,
    /// Seed of environments and learner.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (log.csv, policy.postcard, checkpoint.postcard); default runs/train-<mode>-seed<seed>.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in `<out>` from its last save (`checkpoint.postcard` and the environments'
    /// `envs.postcard`): with the run's own `--mode`, `--envs` and `--seed` it goes on bit for bit
    /// as if it had never stopped (`--iterations` more). The checkpoint's PPO settings carry on
    /// unless `--config` or `--set` is given, which replace them (the network shapes must match).
    #[arg(long)]
    resume: bool,
    /// On resume, start new environments from `--seed` instead of restoring the saved ones (after
    /// a change to the environment, or from a checkpoint saved without them): the learner
    /// continues, on other episodes.
    #[arg(long, requires = "resume")]
    fresh_envs: bool,
    /// The first this many of the iterations train only the critic (the actor and its noise stay):
    /// for an actor that did not come from this run's PPO, such as `warm-start`'s clone. Not
    /// recorded in the checkpoint: a run stopped during its warm-up resumes exactly with the
    /// warm-up iterations it had left (stopped at iteration 25 of a 50-iteration warm-up:
    /// `--resume --critic-warmup 25`).
    #[arg(long, default_value_t = 0)]
    critic_warmup: usize,
    /// On resume, set every action's standard deviation to this (explore less in a fine-tune).
    #[arg(long, requires = "resume")]
    reset_action_std: Option<f32>,
    /// TOML config file (sections `[ppo]`, `[distill]`; every key optional, see train/configs/).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one config value, `section.key=value` (TOML value); repeatable.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Walking only: train on the walking-only robot, whose steering and wheel joints are fixed
    /// joints (18 degrees of freedom instead of 26; cheaper physics). Evaluation keeps the full
    /// robot. An exact resume needs the run's own setting.
    #[arg(long)]
    walking_only_model: bool,
}

fn main() -> ExitCode {
    let command = Cli::parse().command;
    let model = match RobotModel::from_urdf_file(&default_urdf_path()) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let args = match command {
        Cmd::Export {
            checkpoint,
            mode,
            out,
        } => {
            let kind = match mode {
                Mode::Walking => controller::layout::ActionKind::Walking,
                Mode::Wheeled => controller::layout::ActionKind::Wheeled,
            };
            let written = train::runners::export_checkpoint(&checkpoint, kind).and_then(|b| {
                std::fs::write(&out, b).map_err(|e| format!("{}: {e}", out.display()))
            });
            return match written {
                Ok(()) => {
                    println!("policy {}", out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            };
        }
        Cmd::Provenance {
            policy,
            run,
            command,
            eval,
            out,
        } => {
            let written =
                train::provenance::collect(&policy, &run, &command, &eval).and_then(|p| {
                    let text = serde_json::to_string_pretty(&p).map_err(|e| e.to_string())?;
                    std::fs::write(&out, text + "\n").map_err(|e| format!("{}: {e}", out.display()))
                });
            return match written {
                Ok(()) => {
                    println!("provenance {}", out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            };
        }
        Cmd::WarmStart {
            warm,
            out,
            config,
            set,
        } => {
            let cfg = match TrainConfig::load(config.as_deref(), &set) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            if let Err(e) = warm.validate() {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
            return match std::fs::create_dir_all(&out)
                .and_then(|()| std::fs::write(out.join("config.toml"), cfg.to_toml()))
                .map_err(|e| e.to_string())
                .and_then(|()| train::runners::warm_start(model, &warm, cfg.ppo, cfg.distill, &out))
            {
                Ok(_) => {
                    let mode = format!("{:?}", warm.mode).to_lowercase();
                    println!(
                        "{mode} teacher {} (iteration 0); fine-tune: train ppo --mode {mode} --resume --critic-warmup 50 --out {} --envs {} --seed {} --iterations N",
                        out.join("policy.postcard").display(),
                        out.display(),
                        warm.envs,
                        warm.seed
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            };
        }
        Cmd::Bench {
            envs,
            iterations,
            update_samples,
            repeats,
            policy_run,
        } => {
            if envs.contains(&0) || update_samples < 24 {
                eprintln!("error: --envs must be positive and --update-samples at least 24");
                return ExitCode::FAILURE;
            }
            let cfg = train::bench::BenchConfig {
                policy_run,
                envs,
                iterations,
                update_samples,
                repeats,
            };
            train::bench::print_bench(model, &cfg);
            return ExitCode::SUCCESS;
        }
        Cmd::Distill {
            walking,
            walking_expert,
            expert,
            walking_terrains,
            walking_terrain_set,
            walking_hard_levels,
            walking_hard_terrains,
            wheeled,
            wheeled_max_forward_speed_m_s,
            envs,
            steps,
            epochs,
            seed,
            dagger_rounds,
            dagger_epochs,
            init,
            out,
            config,
            set,
        } => {
            let cfg = match TrainConfig::load(config.as_deref(), &set) {
                Ok(c) => {
                    if let Err(e) = std::fs::create_dir_all(&out)
                        .and_then(|()| std::fs::write(out.join("config.toml"), c.to_toml()))
                    {
                        eprintln!("error: {}: {e}", out.display());
                        return ExitCode::FAILURE;
                    }
                    c.distill
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let rounds = DaggerRounds {
                rounds: dagger_rounds,
                epochs: dagger_epochs,
            };
            if let Some(v) = wheeled_max_forward_speed_m_s
                && !(v.is_finite() && v > 0.0)
            {
                eprintln!("error: --wheeled-max-forward-speed must be > 0 m/s, got {v}");
                return ExitCode::FAILURE;
            }
            if expert.any() && !walking_expert {
                eprintln!("error: the --expert-* options need --walking-expert");
                return ExitCode::FAILURE;
            }
            let walking = match (walking, walking_expert) {
                (Some(path), false) => WalkingLabels::Teacher(path),
                _ => WalkingLabels::Expert {
                    gait: expert.gait(),
                    hard: walking_hard_levels.as_deref().map(|l| HardRows {
                        levels: [l[0].min(l[1]), l[0].max(l[1])],
                        terrains: if walking_hard_terrains.is_empty() {
                            walking_terrains.clone()
                        } else {
                            walking_hard_terrains
                        },
                    }),
                    terrains: walking_terrains,
                    terrain_set: walking_terrain_set.set(),
                },
            };
            return match distill(
                model,
                &walking,
                &WheeledLabels {
                    teacher: &wheeled,
                    max_forward_speed_m_s: wheeled_max_forward_speed_m_s,
                },
                envs,
                steps,
                epochs,
                seed,
                rounds,
                init.as_deref(),
                &out,
                cfg,
            ) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            };
        }
        Cmd::Table4 {
            episodes,
            seed,
            walking,
            wheeled,
            student,
            out,
        } => {
            return match run_table4(
                &model,
                [walking, wheeled, student],
                episodes.max(1),
                seed,
                &out,
            ) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            };
        }
        Cmd::Eval {
            policy,
            analytic_wheeled,
            walking_expert,
            episodes,
            mode,
            seed,
            diagnosis,
        } => {
            if diagnosis.expert.any() && !walking_expert {
                eprintln!("error: the --expert-* options need --walking-expert");
                return ExitCode::FAILURE;
            }
            if walking_expert {
                let report =
                    train::eval::evaluate_walking_expert(model, episodes.max(1), seed, &diagnosis);
                println!(
                    "{}",
                    serde_json::to_string_pretty(&report).expect("serialisable")
                );
                return ExitCode::SUCCESS;
            }
            let policy = match (policy, analytic_wheeled) {
                (Some(p), false) => p,
                _ => {
                    let report = train::eval::evaluate_analytic_wheeled(
                        model,
                        episodes.max(1),
                        seed,
                        &diagnosis,
                    );
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&report).expect("serialisable")
                    );
                    return ExitCode::SUCCESS;
                }
            };
            let (bytes, params) = match load_policy_file(&policy) {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let mode = match mode {
                Mode::Walking => controller::layout::LocomotionMode::Walking,
                Mode::Wheeled => controller::layout::LocomotionMode::Wheeled,
            };
            let report = train::eval::evaluate(
                model,
                &bytes,
                &params,
                mode,
                episodes.max(1),
                seed,
                &diagnosis,
            );
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("serialisable")
            );
            return ExitCode::SUCCESS;
        }
        Cmd::Ppo(args) => args,
    };
    run_ppo(model, args)
}

/// `train ppo`: a new run, or the run in `--out` resumed.
fn run_ppo(model: RobotModel, args: PpoArgs) -> ExitCode {
    let PpoArgs {
        mode,
        envs,
        iterations,
        save_interval,
        seed,
        out,
        resume,
        fresh_envs,
        critic_warmup,
        reset_action_std,
        config,
        set,
        walking_only_model,
    } = args;
    if walking_only_model && mode != Mode::Walking {
        eprintln!("error: --walking-only-model is for --mode walking");
        return ExitCode::FAILURE;
    }
    let resume = resume.then_some((
        reset_action_std,
        if fresh_envs {
            ResumeEnvs::Fresh
        } else {
            ResumeEnvs::Exact
        },
    ));
    let train_cfg = match TrainConfig::load(config.as_deref(), &set) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if envs == 0 || iterations == 0 {
        eprintln!("error: --envs and --iterations must be positive");
        return ExitCode::FAILURE;
    }
    let mut cfg = match mode {
        Mode::Walking => EnvConfig::walking(envs, seed),
        Mode::Wheeled => EnvConfig::wheeled(envs, seed),
    };
    cfg.physics.locked_wheel_joints = walking_only_model;
    cfg.rewards = match train_cfg.reward_weights(cfg.rewards) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let name = format!("{mode:?}").to_lowercase();
    let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/train-{name}-seed{seed}")));
    let checkpoint = out.join(CHECKPOINT_FILE);
    let mut runner = match resume {
        Some((reset_std, envs)) => {
            let mut r = match OnPolicyRunner::resume(model, cfg, &out, envs) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: resuming: {e}");
                    if envs == ResumeEnvs::Exact {
                        eprintln!(
                            "hint: an exact resume needs the run's own --mode, --envs and --seed; \
                             --fresh-envs starts new environments instead"
                        );
                    }
                    return ExitCode::FAILURE;
                }
            };
            if (config.is_some() || !set.is_empty())
                && let Err(e) = r.ppo.reconfigure(train_cfg.ppo.clone())
            {
                eprintln!("error: resuming from {}: {e}", checkpoint.display());
                return ExitCode::FAILURE;
            }
            if let Some(std) = reset_std {
                if !(std.is_finite() && std > 0.0) {
                    eprintln!("error: --reset-action-std must be positive, got {std}");
                    return ExitCode::FAILURE;
                }
                r.ppo.set_action_std(std);
            }
            r
        }
        None => {
            let env = VecEnv::new(model, cfg);
            let ppo = Ppo::new(
                env.obs_dim(),
                env.action_dim(),
                env.num_envs(),
                PpoConfig {
                    seed,
                    ..train_cfg.ppo.clone()
                },
            );
            OnPolicyRunner::new(env, ppo)
        }
    };
    // The settings this run actually uses (a resumed run's come from its checkpoint unless replaced).
    let effective = TrainConfig {
        ppo: runner.ppo.cfg.clone(),
        ..train_cfg
    };
    if let Err(e) = std::fs::create_dir_all(&out)
        .and_then(|()| std::fs::write(out.join("config.toml"), effective.to_toml()))
    {
        eprintln!("error: {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    let bar = ProgressBar::new(iterations as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} it {msg}")
            .expect("valid template"),
    );
    bar.set_prefix(format!("ppo {name}"));
    let start = runner.iteration();
    let progress = |it: &train::runners::IterationLog| {
        bar.set_position((it.iteration - start) as u64);
        bar.set_message(format!(
            "return {:.2} reward/step {:.4} level {:.2} track {:.2} m/s std {:.2} {:.0} samples/s",
            it.mean_return,
            it.mean_step_reward,
            it.mean_level,
            it.tracking_rms_m_s,
            it.update.action_std,
            it.samples_per_s
        ));
    };
    let result =
        runner.learn_with_critic_warmup(critic_warmup, iterations, save_interval, &out, progress);
    bar.finish();
    match result {
        Ok(policy) => {
            println!(
                "policy {} and log {}",
                policy.display(),
                out.join("log.csv").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The parameters of the policy file `bytes`, checked as the controller checks them.
fn read_params(bytes: &[u8]) -> Result<Vec<f32>, String> {
    let file = controller::policy::PolicyFile::parse(bytes).map_err(|e| e.to_string())?;
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).map_err(|e| e.to_string())?;
    Ok(params)
}

/// `train table4`: the three policies (`None`: the shipped one) on the same seeds, and the report.
fn run_table4(
    model: &RobotModel,
    paths: [Option<PathBuf>; 3],
    episodes: usize,
    seed: u64,
    out: &std::path::Path,
) -> Result<(), String> {
    let names = ["walking.postcard", "wheeled.postcard", "student.postcard"];
    let paths: Vec<PathBuf> = paths
        .into_iter()
        .zip(names)
        .map(|(p, name)| p.unwrap_or_else(|| sim::policy_io::fixture_policy(name)))
        .collect();
    let loaded = paths
        .iter()
        .map(|p| train::table4::LoadedPolicy::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    let started = std::time::Instant::now();
    let rows = train::table4::table4(model, &loaded[0], &loaded[1], &loaded[2], episodes, seed);
    let table = train::table4::markdown(&rows);
    let io = |e: std::io::Error| format!("{}: {e}", out.display());
    std::fs::create_dir_all(out).map_err(io)?;
    std::fs::write(out.join("table4.md"), &table).map_err(io)?;
    std::fs::write(
        out.join("table4.json"),
        serde_json::to_string_pretty(&rows).expect("serialisable"),
    )
    .map_err(io)?;
    let report = format!(
        "# The paper's Table 4\n\nEach mode's teacher (individual) and the student in that mode \
         (distilled), {episodes} episodes each on the same environments (seed {seed}; all ten levels, \
         noise, passenger randomisation and disturbances on). Rewards are episode sums with this \
         repository's reward terms, which follow the reference's (`docs/design.md`); the paper's \
         figures are for its robot and simulator.\n\nPolicies: {}, {}, {}.\n\n{table}\n\
         Data: `table4.json` (the full evaluations).\n",
        paths[0].display(),
        paths[1].display(),
        paths[2].display(),
    );
    std::fs::write(out.join("report.md"), report).map_err(io)?;
    print!("{table}");
    println!(
        "wall time {:.1} s; run folder {} (report.md)",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

fn load_policy_file(path: &std::path::Path) -> Result<(Vec<u8>, Vec<f32>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let params = read_params(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((bytes, params))
}

/// The student network of the policy file at `path`, which must be a student of sizes `dims` (the
/// distillation config's).
fn initial_student(path: &std::path::Path, dims: &[usize]) -> Result<train::modules::Mlp, String> {
    let (bytes, params) = load_policy_file(path)?;
    let file = controller::policy::PolicyFile::parse(&bytes).map_err(|e| e.to_string())?;
    let header = file.header();
    if header.action_kind != controller::layout::ActionKind::Student {
        return Err(format!(
            "{} is a {:?} policy, expected a student",
            path.display(),
            header.action_kind
        ));
    }
    if header.shape.dims() != dims {
        return Err(format!(
            "{} has layer sizes {:?}, the config's student {dims:?}",
            path.display(),
            header.shape.dims()
        ));
    }
    train::modules::Mlp::from_params(dims, &params)
        .ok_or_else(|| format!("{}: parameters do not fit its sizes", path.display()))
}

/// DAgger rounds after the first fit.
#[derive(Clone, Copy, Debug)]
struct DaggerRounds {
    rounds: usize,
    epochs: usize,
}

/// The controller's policy over a parsed file and its parameters.
fn policy_of<'a>(
    file: &'a controller::policy::PolicyFile<'a>,
    params: &'a [f32],
) -> Result<controller::policy::Policy<'a>, String> {
    controller::policy::Policy::new(file, params).map_err(|e| e.to_string())
}

/// Who labels the student's walking states.
enum WalkingLabels {
    /// A walking teacher policy file.
    Teacher(PathBuf),
    /// The model-based walking expert.
    Expert {
        /// Its gait settings.
        gait: sim::walking_expert::GaitParams,
        /// The sub-terrains it walks on (none: the training's).
        terrains: Vec<sim::terrain::SubTerrain>,
        /// Their parameter ranges.
        terrain_set: sim::terrain::TerrainSet,
        /// Extra rows at the hardest levels, if any.
        hard: Option<HardRows>,
    },
}

/// An extra walking collection at a few levels only (`distill --walking-hard-levels`).
struct HardRows {
    /// The levels, `[lo, hi]` (both included).
    levels: [u32; 2],
    /// The sub-terrains (none: the training's).
    terrains: Vec<sim::terrain::SubTerrain>,
}

/// Who labels the student's wheeled states, and under which commands.
struct WheeledLabels<'a> {
    /// The wheeled teacher policy file.
    teacher: &'a std::path::Path,
    /// The fastest forward command, m/s (none: the reference's).
    max_forward_speed_m_s: Option<f32>,
}

#[allow(clippy::too_many_arguments)] // reason: the CLI's flat argument list, used once
fn distill(
    model: RobotModel,
    walking: &WalkingLabels,
    wheeled: &WheeledLabels<'_>,
    envs: usize,
    steps: usize,
    epochs: usize,
    seed: u64,
    dagger: DaggerRounds,
    init: Option<&std::path::Path>,
    out: &std::path::Path,
    cfg: train::algorithms::DistillConfig,
) -> Result<(), String> {
    use controller::layout::{ActionKind, STUDENT_ACTION_DIM, STUDENT_OBS_DIM};
    use controller::policy::PolicyFile;
    use train::algorithms::{
        Dataset, DistillConfig, Distiller, collect_in, collect_walking_expert_labels,
        teacher_env_config,
    };
    let mut loaded = Vec::new();
    let mut teacher_files = vec![(wheeled.teacher, ActionKind::Wheeled)];
    if let WalkingLabels::Teacher(path) = walking {
        teacher_files.insert(0, (path.as_path(), ActionKind::Walking));
    }
    for (path, kind) in teacher_files {
        let (bytes, params) = load_policy_file(path)?;
        let file = PolicyFile::parse(&bytes).map_err(|e| e.to_string())?;
        if file.header().action_kind != kind {
            return Err(format!(
                "{} is a {:?} policy, expected {kind:?}",
                path.display(),
                file.header().action_kind
            ));
        }
        loaded.push((bytes, params));
    }
    let files = loaded
        .iter()
        .map(|(b, _)| PolicyFile::parse(b).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let teachers = files
        .iter()
        .zip(&loaded)
        .map(|(f, (_, p))| policy_of(f, p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut data = Dataset::student();
    // The walking collections' environments: all levels, and the hard rows' if asked for.
    let walking_envs = |seed: u64| -> Vec<sim::env::EnvConfig> {
        let cfg = sim::env::EnvConfig::walking(envs, seed).at_every_level();
        match walking {
            WalkingLabels::Expert {
                terrains,
                terrain_set,
                hard,
                ..
            } => {
                let all = sim::env::EnvConfig {
                    terrain_set: *terrain_set,
                    ..cfg.clone().on_terrains(terrains)
                };
                let hard = hard.as_ref().map(|h| sim::env::EnvConfig {
                    terrain_set: *terrain_set,
                    ..sim::env::EnvConfig::walking(envs, seed ^ 0x4a2d_0000)
                        .on_terrains(&h.terrains)
                        .at_levels(h.levels[0], h.levels[1])
                });
                std::iter::once(all).chain(hard).collect()
            }
            WalkingLabels::Teacher(_) => vec![cfg],
        }
    };
    if let WalkingLabels::Expert { gait, .. } = walking {
        for cfg in walking_envs(seed) {
            let part = collect_walking_expert_labels(model.clone(), cfg, gait, None, steps);
            println!("collected {} samples under the walking expert", part.len());
            data.extend(&part);
        }
    }
    // A teacher's own environments, the wheeled ones perhaps with faster commands.
    let teacher_envs = |kind: ActionKind, seed: u64| {
        let cfg = teacher_env_config(kind, envs, seed);
        match (kind, wheeled.max_forward_speed_m_s) {
            (ActionKind::Wheeled, Some(v)) => cfg.with_max_forward_speed(v),
            _ => cfg,
        }
    };
    for teacher in &teachers {
        let part = collect_in(
            model.clone(),
            teacher,
            None,
            teacher_envs(teacher.kind(), seed),
            steps,
        );
        println!(
            "collected {} samples under the {:?} teacher",
            part.len(),
            teacher.kind()
        );
        data.extend(&part);
    }
    let cfg = DistillConfig {
        max_epochs: epochs,
        seed,
        ..cfg
    };
    let mut d = Distiller::new(STUDENT_OBS_DIM, STUDENT_ACTION_DIM, cfg);
    if let Some(path) = init {
        d.student = initial_student(path, &d.student.dims())?;
        let all: Vec<usize> = (0..data.len()).collect();
        println!(
            "student starts from {} (loss {:.6} on the new data)",
            path.display(),
            d.loss(&data, &all)
        );
    }
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let print = |round: usize, l: &train::algorithms::EpochLog| {
        println!(
            "round {round} epoch {:4}  train {:.6}  validation {:.6}",
            l.epoch, l.train_loss, l.validation_loss
        )
    };
    let logs = d.fit_with_rounds(
        &mut data,
        dagger.rounds,
        dagger.epochs,
        |round, student| {
            let bytes = train::runners::export_mlp(student, ActionKind::Student)
                .map_err(|e| e.to_string())?;
            let params = read_params(&bytes)?;
            let file = PolicyFile::parse(&bytes).map_err(|e| e.to_string())?;
            let student = policy_of(&file, &params)?;
            let mut rows = Dataset::student();
            if let WalkingLabels::Expert { gait, .. } = walking {
                for cfg in walking_envs(seed + round as u64) {
                    let part = collect_walking_expert_labels(
                        model.clone(),
                        cfg,
                        gait,
                        Some(&student),
                        steps,
                    );
                    println!(
                        "round {round}: {} samples with the student driving, the walking expert \
                         labelling",
                        part.len()
                    );
                    rows.extend(&part);
                }
            }
            for teacher in &teachers {
                let part = collect_in(
                    model.clone(),
                    teacher,
                    Some(&student),
                    teacher_envs(teacher.kind(), seed + round as u64),
                    steps,
                );
                println!(
                    "round {round}: {} samples with the student driving in {:?} mode",
                    part.len(),
                    teacher.kind()
                );
                rows.extend(&part);
            }
            Ok::<_, String>(rows)
        },
        print,
    )?;
    train::runners::write_fit_log(out, "distill", "Distillation loss (0.5 MSE)", &logs)
        .map_err(|e| e.to_string())?;
    let bytes =
        train::runners::export_mlp(&d.student, ActionKind::Student).map_err(|e| e.to_string())?;
    std::fs::write(out.join("student.postcard"), bytes).map_err(|e| e.to_string())?;
    println!("student {}", out.join("student.postcard").display());
    Ok(())
}
