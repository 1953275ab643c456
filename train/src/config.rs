//! Run configuration: the learner's typed settings loaded from a TOML file and overridden from the
//! command line (`--set ppo.entropy_coef=0.005`), as rsl_rl's runner reads one config object.
//!
//! Every field has the documented default of its struct, so a file names only what it changes;
//! unknown keys and values of the wrong type are errors that name the key.

use std::collections::BTreeMap;
use std::path::Path;

use sim_core::env::{REWARD_TERMS, RewardWeights};

use crate::TrainError;
use crate::algorithms::{DistillConfig, PpoConfig};

/// Everything a `train` run reads from its config file.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// PPO settings of `train ppo` (REFERENCE 7.1 defaults).
    pub ppo: PpoConfig,
    /// Distillation settings of `train distill` (REFERENCE 7.2 defaults).
    pub distill: DistillConfig,
    /// Reward weights of `train ppo` that replace the mode's (REFERENCE 4), by term name
    /// ([`REWARD_TERMS`]): `[rewards]` with `termination = -200.0`. Empty: the reference's weights.
    /// `train eval` always reports the reference's reward.
    pub rewards: BTreeMap<String, f32>,
}

impl TrainConfig {
    /// Loads `file` (or the defaults when `None`) and applies `overrides`, each `section.key=value`
    /// with a TOML value (`ppo.actor_hidden=[256,256]`, `ppo.desired_kl=0.02`).
    pub fn load(file: Option<&Path>, overrides: &[String]) -> Result<Self, TrainError> {
        let mut table = match file {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(TrainError::io(path))?;
                text.parse::<toml::Table>()
                    .map_err(|e| TrainError::malformed(path, e))?
            }
            None => toml::Table::new(),
        };
        for item in overrides {
            apply_override(&mut table, item)?;
        }
        let config: TrainConfig = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| TrainError::Config(format!("config: {}", e.message())))?;
        config.validate()?;
        Ok(config)
    }

    /// `defaults` (the mode's weights) with [`Self::rewards`] applied.
    pub fn reward_weights(&self, defaults: RewardWeights) -> Result<RewardWeights, TrainError> {
        self.rewards
            .iter()
            .try_fold(defaults, |w, (name, &weight)| {
                if !weight.is_finite() {
                    return Err(TrainError::Config(format!(
                        "config: rewards.{name} must be finite"
                    )));
                }
                w.with(name, weight).ok_or_else(|| {
                    TrainError::Config(format!(
                        "config: rewards.{name} is not a reward term (terms: {})",
                        REWARD_TERMS.join(", ")
                    ))
                })
            })
    }

    /// Rejects values no run can use, with the key that holds them.
    pub fn validate(&self) -> Result<(), TrainError> {
        self.reward_weights(RewardWeights::WALKING)?;
        let p = &self.ppo;
        let checks: [(bool, &str); 12] = [
            (
                p.num_steps_per_env > 0,
                "ppo.num_steps_per_env must be positive",
            ),
            (
                p.learning_epochs > 0,
                "ppo.learning_epochs must be positive",
            ),
            (
                p.num_mini_batches > 0,
                "ppo.num_mini_batches must be positive",
            ),
            (p.clip_param > 0.0, "ppo.clip_param must be positive"),
            (p.learning_rate > 0.0, "ppo.learning_rate must be positive"),
            (
                (0.0..=1.0).contains(&p.gamma),
                "ppo.gamma must be in [0, 1]",
            ),
            ((0.0..=1.0).contains(&p.lam), "ppo.lam must be in [0, 1]"),
            (
                p.init_noise_std > 0.0,
                "ppo.init_noise_std must be positive",
            ),
            (
                !p.actor_hidden.contains(&0),
                "ppo.actor_hidden sizes must be positive",
            ),
            (
                !p.critic_hidden.contains(&0),
                "ppo.critic_hidden sizes must be positive",
            ),
            (
                self.distill.batch_size > 0,
                "distill.batch_size must be positive",
            ),
            (
                self.distill.validation_fraction > 0.0 && self.distill.validation_fraction < 1.0,
                "distill.validation_fraction must be in (0, 1)",
            ),
        ];
        match checks.iter().find(|(ok, _)| !ok) {
            Some((_, why)) => Err(TrainError::Config(format!("config: {why}"))),
            None => Ok(()),
        }
    }

    /// Writes the config as `dir/config.toml` (creating `dir`): the settings the run in `dir` uses.
    pub fn save_in(&self, dir: &Path) -> Result<(), TrainError> {
        std::fs::create_dir_all(dir).map_err(TrainError::io(dir))?;
        let path = dir.join("config.toml");
        std::fs::write(&path, self.to_toml()).map_err(TrainError::io(&path))
    }

    /// The config as TOML text, for a run folder's provenance. Floats are written as the shortest
    /// decimal that reads back as the same f32 (`0.2`, not `0.20000000298023224`).
    pub fn to_toml(&self) -> String {
        fn shorten(v: &mut toml::Value) {
            match v {
                toml::Value::Float(f) => {
                    *f = format!("{}", *f as f32).parse().unwrap_or(*f);
                }
                toml::Value::Array(a) => a.iter_mut().for_each(shorten),
                toml::Value::Table(t) => t.iter_mut().for_each(|(_, v)| shorten(v)),
                _ => {}
            }
        }
        match toml::Value::try_from(self) {
            Ok(mut v) => {
                shorten(&mut v);
                toml::to_string(&v).unwrap_or_default()
            }
            Err(_) => String::new(),
        }
    }
}

fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), TrainError> {
    let bad = || TrainError::Config(format!("--set {item}: expected section.key=value"));
    let (key, value) = item.split_once('=').ok_or_else(bad)?;
    let (section, field) = key.trim().split_once('.').ok_or_else(bad)?;
    // A TOML value; a bare word that does not parse as one is taken as a string.
    let parsed = format!("v = {}", value.trim())
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.trim().to_owned()));
    let entry = table
        .entry(section.to_owned())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(t) => {
            t.insert(field.to_owned(), parsed);
            Ok(())
        }
        _ => Err(TrainError::Config(format!(
            "--set {item}: {section} is not a section"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_without_a_file() {
        assert_eq!(
            TrainConfig::load(None, &[]).unwrap(),
            TrainConfig::default()
        );
    }

    #[test]
    fn overrides_replace_single_fields() {
        let c = TrainConfig::load(
            None,
            &[
                "ppo.entropy_coef=0.005".into(),
                "ppo.actor_hidden=[64, 64]".into(),
                "ppo.desired_kl=0.02".into(),
                "distill.patience=7".into(),
            ],
        )
        .unwrap();
        assert_eq!(c.ppo.entropy_coef, 0.005);
        assert_eq!(c.ppo.actor_hidden, vec![64, 64]);
        assert_eq!(c.ppo.desired_kl, Some(0.02));
        assert_eq!(c.distill.patience, 7);
        assert_eq!(c.ppo.gamma, PpoConfig::default().gamma);
    }

    #[test]
    fn bad_keys_and_values_are_named() {
        let e = TrainConfig::load(None, &["ppo.entropy=0.1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("entropy"), "{e}");
        let e = TrainConfig::load(None, &["ppo.gamma=\"high\"".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("config"), "{e}");
        let e = TrainConfig::load(None, &["ppo.gamma=1.5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("ppo.gamma"), "{e}");
        let e = TrainConfig::load(None, &["gamma=0.9".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("section.key"), "{e}");
    }

    #[test]
    fn reward_weights_replace_the_modes_by_name() {
        let c = TrainConfig::load(
            None,
            &[
                "rewards.termination=-200.0".into(),
                "rewards.feet_air_time=0.5".into(),
            ],
        )
        .unwrap();
        let w = c.reward_weights(RewardWeights::WHEELED).unwrap();
        assert_eq!((w.termination, w.feet_air_time), (-200.0, 0.5));
        assert_eq!(
            w.track_lin_vel_xy_exp,
            RewardWeights::WHEELED.track_lin_vel_xy_exp
        );
        assert_eq!(
            TrainConfig::default()
                .reward_weights(RewardWeights::WALKING)
                .unwrap(),
            RewardWeights::WALKING
        );
        let e = TrainConfig::load(None, &["rewards.feet=0.5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("rewards.feet is not a reward term"), "{e}");
        let e = TrainConfig::load(None, &["rewards.termination=\"big\"".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("config"), "{e}");
    }

    #[test]
    fn floats_are_written_short() {
        let text = TrainConfig::default().to_toml();
        assert!(text.contains("clip_param = 0.2\n"), "{text}");
    }

    #[test]
    fn round_trips_through_toml() {
        let c = TrainConfig::load(
            None,
            &[
                "ppo.init_noise_std=0.3".into(),
                "rewards.termination=-200.0".into(),
            ],
        )
        .unwrap();
        let text = c.to_toml();
        let back: TrainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
    }
}
