//! The terrain-level curriculum (REFERENCE 5.4): promote an environment whose robot walked out of its
//! tile, demote one that covered less than half its commanded distance.

use rand::{Rng, RngExt};

use crate::terrain::{SubTerrain, TILE_SIZE_M};

/// Curriculum settings.
#[derive(Clone, Debug, PartialEq)]
pub struct CurriculumConfig {
    /// Sub-terrains; environment `i` trains on `kinds[i % len]` (Isaac Lab assigns columns evenly).
    pub kinds: Vec<SubTerrain>,
    /// Number of levels (10 rows in the reference).
    pub levels: u32,
    /// Initial levels are drawn from `min_initial_level..=max_initial_level` (0 and 5).
    pub min_initial_level: u32,
    /// See [`Self::min_initial_level`].
    pub max_initial_level: u32,
    /// Whether levels change at all.
    pub enabled: bool,
}

impl CurriculumConfig {
    /// Walking: the six sub-terrains, 10 levels, initial up to 5.
    pub fn walking() -> Self {
        Self {
            kinds: SubTerrain::TRAINING.to_vec(),
            levels: 10,
            min_initial_level: 0,
            max_initial_level: 5,
            enabled: true,
        }
    }
    /// Wheeled: the two pyramid slopes (REFERENCE 5.5, gen-2 wheeled).
    pub fn wheeled() -> Self {
        Self {
            kinds: vec![SubTerrain::PyramidSlope, SubTerrain::InvertedPyramidSlope],
            levels: 10,
            min_initial_level: 0,
            max_initial_level: 5,
            enabled: true,
        }
    }
}

/// One environment's level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Curriculum {
    /// Current level, `0..levels`.
    pub level: u32,
}

impl Curriculum {
    /// A random initial level.
    pub fn initial(cfg: &CurriculumConfig, rng: &mut impl Rng) -> Self {
        let hi = cfg.max_initial_level.min(cfg.levels - 1);
        Self {
            level: rng.random_range(cfg.min_initial_level.min(hi)..=hi),
        }
    }

    /// Difficulty of a tile at this level: `(level + U(0, 1)) / levels` (Isaac Lab).
    pub fn difficulty(&self, cfg: &CurriculumConfig, rng: &mut impl Rng) -> f32 {
        (self.level as f32 + rng.random_range(0.0..1.0)) / cfg.levels as f32
    }

    /// Update at the end of an episode: `distance_m` from the tile centre, commanded planar speed
    /// `command_speed_m_s`, episode length `episode_s`. Above the top level, a random level.
    pub fn update(
        &mut self,
        cfg: &CurriculumConfig,
        distance_m: f32,
        command_speed_m_s: f32,
        episode_s: f32,
        rng: &mut impl Rng,
    ) {
        if !cfg.enabled {
            return;
        }
        let up = distance_m > TILE_SIZE_M / 2.0;
        let down = !up && distance_m < 0.5 * command_speed_m_s * episode_s;
        if up {
            self.level += 1;
            if self.level >= cfg.levels {
                self.level = rng.random_range(0..cfg.levels);
            }
        } else if down {
            self.level = self.level.saturating_sub(1);
        }
    }
}
