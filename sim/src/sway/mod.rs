//! The passenger's sway in each mode (the paper's section 6.3; `docs/design.md`, "Sway analysis"):
//! the passenger body's position at 50 Hz in every environment's first episode on the two slope
//! sub-terrains, differentiated twice, its Welch spectrum per axis averaged over the environments,
//! and, beyond the paper, the ride comfort that ISO 2631-1 assigns to the same accelerations.
//!
//! `cargo run --release -p sim -- sway` runs it with the shipped student in both modes.

pub mod spectrum;

use std::fmt::Write as _;
use std::path::Path;

use controller::layout::{LocomotionMode, MAX_ACTION_DIM};
use controller::policy::Policy;
use rayon::prelude::*;

use crate::comfort::iso2631;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;
use sim_core::terrain::SubTerrain;
use spectrum::{Spectrum, Welch, gradient, mean_spectrum};

/// How the sway is measured (REFERENCE 8's procedure by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwayConfig {
    /// Environments per mode (the reference: 100).
    pub envs: usize,
    /// Seed of the environments.
    pub seed: u64,
    /// Samples per Welch segment (the reference: 500, 10 s at 50 Hz: 0.1 Hz bins).
    pub segment: usize,
    /// Points of the common frequency grid (the reference: 1,024).
    pub grid_points: usize,
    /// Top of the common grid, Hz (the reference: 10, or the lowest Nyquist frequency if lower).
    pub grid_max_hz: f64,
    /// Passenger randomisation and disturbances (the reference's by default).
    pub passenger: sim_core::passenger::PassengerConfig,
    /// The start of each episode left out, s: the robot is dropped onto the ground and settles
    /// ([`SETTLE_S`]; the reference records from the first step).
    pub settle_s: f64,
}

/// The start of each episode the sway analysis leaves out by default, s: the drop onto the ground at
/// an episode's start and its settling are over within it, and they are not the ride.
pub const SETTLE_S: f64 = 2.0;

impl SwayConfig {
    /// The reference's procedure with `envs` environments.
    pub fn reference(envs: usize, seed: u64) -> Self {
        Self {
            envs,
            seed,
            segment: 500,
            grid_points: 1024,
            grid_max_hz: 10.0,
            passenger: sim_core::passenger::PassengerConfig::REFERENCE,
            settle_s: SETTLE_S,
        }
    }
}

/// Control (and sampling) rate, Hz.
const SAMPLE_RATE_HZ: f64 = 50.0;
/// Gravity, m/s^2, for the seat's specific force.
const GRAVITY_M_S2: f64 = 9.81;
/// Axis names.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// One environment's first episode: the passenger's world position and the base's orientation, one
/// sample per control tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// Passenger centre of mass, world frame, m.
    pub position_m: Vec<[f64; 3]>,
    /// Base orientation `(x, y, z, w)` quaternion, world from body.
    pub orientation: Vec<[f64; 4]>,
    /// Whether the episode ended in a fall (not a time-out).
    pub fell: bool,
}

impl Track {
    /// World-frame acceleration of the passenger, m/s^2, per axis (twice `numpy.gradient`).
    pub fn world_acceleration(&self) -> [Vec<f64>; 3] {
        let dt = 1.0 / SAMPLE_RATE_HZ;
        std::array::from_fn(|k| {
            let x: Vec<f64> = self.position_m.iter().map(|p| p[k]).collect();
            gradient(&gradient(&x, dt), dt)
        })
    }

    /// The specific force a seat accelerometer measures, m/s^2, in the body frame (x forward, y left,
    /// z up): the world acceleration minus gravity, rotated into the base (the chair is rigid on it).
    /// Tilting then shows as the gravity component it moves between axes, as the passenger feels it.
    pub fn seat_acceleration(&self) -> [Vec<f64>; 3] {
        let world = self.world_acceleration();
        let mut seat: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(world[0].len()));
        for (i, q) in self.orientation.iter().enumerate() {
            let a = [world[0][i], world[1][i], world[2][i] + GRAVITY_M_S2];
            let b = rotate_inverse(*q, a);
            for k in 0..3 {
                seat[k].push(b[k]);
            }
        }
        seat
    }
}

/// `q^-1 v` for a unit quaternion `(x, y, z, w)`.
fn rotate_inverse(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let (x, y, z, w) = (-q[0], -q[1], -q[2], q[3]);
    // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v);
    let t2 = cross(u, t);
    std::array::from_fn(|k| v[k] + 2.0 * w * t[k] + 2.0 * t2[k])
}

/// Runs `policy` in `mode` on the two slope sub-terrains (every level, the reference's commands,
/// noise, passenger randomisation and disturbances) until every environment has finished its first
/// episode (at most 20 s), and returns each one's track from `cfg.settle_s` into the episode on (an
/// episode that ends sooner leaves an empty track).
pub fn collect(
    model: &RobotModel,
    policy: &Policy<'_>,
    mode: LocomotionMode,
    cfg: &SwayConfig,
) -> Vec<Track> {
    let mut env_cfg = match mode {
        LocomotionMode::Walking => EnvConfig::walking(cfg.envs, cfg.seed),
        LocomotionMode::Wheeled => EnvConfig::wheeled(cfg.envs, cfg.seed),
    }
    .on_terrains(&[SubTerrain::PyramidSlope, SubTerrain::InvertedPyramidSlope])
    .at_every_level();
    env_cfg.kind = policy.kind();
    env_cfg.mode = mode;
    env_cfg.passenger = cfg.passenger;
    let mut env = VecEnv::new(model.clone(), env_cfg);
    let n = env.num_envs();
    let mut tracks = vec![Track::default(); n];
    let mut done = vec![false; n];
    while done.iter().any(|d| !d) {
        for (i, track) in tracks.iter_mut().enumerate() {
            if !done[i] && env.world(i).time_s() >= cfg.settle_s {
                let world = env.world(i);
                let p = world.passenger_position();
                let r = world.base_pose().rotation;
                track.position_m.push([p.x, p.y, p.z].map(f64::from));
                track.orientation.push([r.x, r.y, r.z, r.w].map(f64::from));
            }
        }
        let ad = env.action_dim();
        let actions: Vec<f32> = env
            .observations()
            .par_chunks(env.obs_dim())
            .flat_map_iter(|obs| {
                let mut out = [0.0; MAX_ACTION_DIM];
                policy.infer(obs, &mut out);
                out[..ad].to_vec()
            })
            .collect();
        for e in env.step(&actions).episodes {
            if !done[e.env] {
                done[e.env] = true;
                tracks[e.env].fell = !e.timed_out();
            }
        }
    }
    tracks
}

/// One axis's figures in one mode and frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AxisFigures {
    /// The averaged spectrum's peak, Hz (the paper's dominant frequency).
    pub dominant_hz: f64,
    /// The reference notebook's "energy": each environment's Welch bins summed, averaged over the
    /// environments, (m/s^2)^2 / Hz.
    pub energy: f64,
    /// The averaged spectrum's power from 0 Hz to the grid's top, (m/s^2)^2.
    pub band_power_m2_s4: f64,
    /// ISO 2631-1 weighted r.m.s. acceleration (`W_d` on x and y, `W_k` on z), r.m.s. over the
    /// environments, m/s^2.
    pub weighted_rms_m_s2: f64,
}

/// One mode's sway in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSway {
    /// Per axis x, y, z.
    pub axes: [AxisFigures; 3],
    /// Per axis, the spectrum averaged over the environments on the common grid.
    pub spectra: [Spectrum; 3],
    /// ISO 2631-1's point vibration total value (axis factors 1), m/s^2.
    pub vibration_total_m_s2: f64,
    /// ISO 2631-1 Annex C's reaction to it.
    pub comfort: &'static str,
}

/// One mode's sway.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeSway {
    /// The mode.
    pub mode: LocomotionMode,
    /// Environments (episodes).
    pub episodes: usize,
    /// Of them, falls.
    pub falls: usize,
    /// Mean episode length, s.
    pub mean_length_s: f64,
    /// Of the episodes, those long enough past the settle to enter the figures
    /// ([`MIN_TRACK_SAMPLES`]); with none, the figures are not measured and are printed as such.
    pub measured_episodes: usize,
    /// The world frame's figures (the reference's analysis).
    pub world: FrameSway,
    /// The seat (body) frame's figures, specific force.
    pub seat: FrameSway,
}

/// The shortest track that enters the spectra, samples (1 s): an episode that fell during the
/// settle leaves a track too short for one (it still counts among the episodes and the falls).
pub const MIN_TRACK_SAMPLES: usize = 50;

/// Analyses the tracks of one mode.
pub fn analyse(mode: LocomotionMode, tracks: &[Track], cfg: &SwayConfig) -> ModeSway {
    let long: Vec<&Track> = tracks
        .iter()
        .filter(|t| t.position_m.len() >= MIN_TRACK_SAMPLES)
        .collect();
    let world: Vec<[Vec<f64>; 3]> = long.par_iter().map(|t| t.world_acceleration()).collect();
    let seat: Vec<[Vec<f64>; 3]> = long.par_iter().map(|t| t.seat_acceleration()).collect();
    let samples: usize = tracks.iter().map(|t| t.position_m.len()).sum();
    ModeSway {
        mode,
        episodes: tracks.len(),
        falls: tracks.iter().filter(|t| t.fell).count(),
        mean_length_s: samples as f64 / SAMPLE_RATE_HZ / tracks.len().max(1) as f64,
        measured_episodes: long.len(),
        world: frame_sway(&world, cfg),
        seat: frame_sway(&seat, cfg),
    }
}

fn frame_sway(accelerations: &[[Vec<f64>; 3]], cfg: &SwayConfig) -> FrameSway {
    let welch = Welch::new(cfg.segment);
    let axis = |k: usize| {
        let spectra: Vec<Spectrum> = accelerations
            .par_iter()
            .map(|a| welch.psd(&a[k], SAMPLE_RATE_HZ))
            .collect();
        let top_hz = spectra
            .iter()
            .map(Spectrum::max_frequency_hz)
            .fold(cfg.grid_max_hz, f64::min);
        let gridded: Vec<Spectrum> = spectra
            .iter()
            .map(|s| s.resampled(top_hz, cfg.grid_points))
            .collect();
        let mean = mean_spectrum(&gridded);
        let energy = spectra
            .iter()
            .map(|s| s.density.iter().sum::<f64>())
            .sum::<f64>()
            / spectra.len().max(1) as f64;
        let weighting = if k == 2 { iso2631::W_K } else { iso2631::W_D };
        // Collected before the sum: a rayon sum's order follows the thread split, this one's does not.
        let mean_square = accelerations
            .par_iter()
            .map(|a| weighting.weighted_rms(&a[k], SAMPLE_RATE_HZ).powi(2))
            .collect::<Vec<f64>>()
            .iter()
            .sum::<f64>()
            / accelerations.len().max(1) as f64;
        let figures = AxisFigures {
            dominant_hz: mean.peak_hz(),
            energy,
            band_power_m2_s4: mean.band_power(0.0, top_hz),
            weighted_rms_m_s2: mean_square.sqrt(),
        };
        (figures, mean)
    };
    let [(x, sx), (y, sy), (z, sz)] = [axis(0), axis(1), axis(2)];
    let total = iso2631::vector_sum([
        x.weighted_rms_m_s2,
        y.weighted_rms_m_s2,
        z.weighted_rms_m_s2,
    ]);
    FrameSway {
        axes: [x, y, z],
        spectra: [sx, sy, sz],
        vibration_total_m_s2: total,
        comfort: iso2631::comfort_label(total),
    }
}

/// The figures as a Markdown table, one row per mode, frame and axis.
pub fn markdown_table(modes: &[ModeSway]) -> String {
    let mut s = String::from(
        "| mode | frame | axis | dominant Hz | energy (notebook) | power 0-10 Hz (m/s^2)^2 | ISO 2631 a_w m/s^2 |\n|---|---|---|---|---|---|---|\n",
    );
    for m in modes {
        for (frame, f) in [("world", &m.world), ("seat", &m.seat)] {
            for (k, a) in f.axes.iter().enumerate() {
                if m.measured_episodes == 0 {
                    let _ = writeln!(
                        s,
                        "| {:?} | {frame} | {} | - | - | - | - |",
                        m.mode, AXES[k]
                    );
                    continue;
                }
                let _ = writeln!(
                    s,
                    "| {:?} | {frame} | {} | {:.2} | {:.4} | {:.4} | {:.3} |",
                    m.mode,
                    AXES[k],
                    a.dominant_hz,
                    a.energy,
                    a.band_power_m2_s4,
                    a.weighted_rms_m_s2
                );
            }
        }
    }
    s.push_str("\n| mode | frame | episodes (measured) | falls | ISO 2631 vibration total m/s^2 | comfort (ISO 2631-1 Annex C) |\n|---|---|---|---|---|---|\n");
    for m in modes {
        for (frame, f) in [("world", &m.world), ("seat", &m.seat)] {
            let (total, comfort) = if m.measured_episodes == 0 {
                (
                    "-".to_string(),
                    "not measured: no episode lasted 1 s past the settle",
                )
            } else {
                (format!("{:.3}", f.vibration_total_m_s2), f.comfort)
            };
            let _ = writeln!(
                s,
                "| {:?} | {frame} | {} ({}) | {} | {total} | {comfort} |",
                m.mode, m.episodes, m.measured_episodes, m.falls
            );
        }
    }
    s
}

/// The averaged spectra as CSV: `frequency_hz`, then one column per mode, frame and axis.
pub fn spectra_csv(modes: &[ModeSway]) -> String {
    let row = |k: usize| {
        let mut f = vec![(
            "frequency_hz".to_string(),
            modes
                .first()
                .map_or(0.0, |m| m.world.spectra[0].frequency_hz(k))
                .to_string(),
        )];
        for m in modes {
            for (frame, sway) in [("world", &m.world), ("seat", &m.seat)] {
                for (axis, spectrum) in AXES.iter().zip(&sway.spectra) {
                    f.push((
                        format!("{:?}_{frame}_{axis}", m.mode),
                        spectrum.density.get(k).copied().unwrap_or(0.0).to_string(),
                    ));
                }
            }
        }
        f
    };
    let bins = modes
        .first()
        .map_or(0, |m| m.world.spectra[0].density.len());
    crate::table::csv_of_named((0..bins).map(row))
}

/// Writes `sway.csv`, `sway.md`, `sway.json`, one plot per frame and axis
/// (`psd_{world,seat}_{x,y,z}.svg` and `.png`, walking red, wheeled blue) and `report.md` into `dir`.
pub fn write_report(
    dir: &Path,
    modes: &[ModeSway],
    cfg: &SwayConfig,
) -> Result<(), sim_core::SimError> {
    let settle = cfg.settle_s;
    use plotters::style::RGBAColor;
    sim_core::error::create_dir(dir)?;
    let write = |name: &str, contents: &str| sim_core::error::write_file(&dir.join(name), contents);
    write("sway.csv", &spectra_csv(modes))?;
    let table = markdown_table(modes);
    write("sway.md", &table)?;
    let json: Vec<serde_json::Value> = modes
        .iter()
        .map(|m| {
            // With no episode measured the figures are absent (null), not zeros.
            let frame = |f: &FrameSway| {
                (m.measured_episodes > 0).then(|| {
                    serde_json::json!({ "axes": f.axes, "vibration_total_m_s2": f.vibration_total_m_s2, "comfort": f.comfort })
                })
            };
            serde_json::json!({
                "mode": format!("{:?}", m.mode),
                "episodes": m.episodes,
                "falls": m.falls,
                "mean_length_s": m.mean_length_s,
                "measured_episodes": m.measured_episodes,
                "world": frame(&m.world),
                "seat": frame(&m.seat),
            })
        })
        .collect();
    let json = serde_json::to_string_pretty(&json)
        .map_err(|e| sim_core::SimError::encode("sway.json", e))?;
    write("sway.json", &json)?;
    let mut plots = String::new();
    for frame in ["world", "seat"] {
        for (k, axis) in AXES.iter().enumerate() {
            let series: Vec<crate::report::ColouredSeries> = modes
                .iter()
                .map(|m| {
                    let f = if frame == "world" { &m.world } else { &m.seat };
                    let colour = match m.mode {
                        LocomotionMode::Walking => RGBAColor(220, 30, 30, 1.0),
                        LocomotionMode::Wheeled => RGBAColor(30, 60, 220, 1.0),
                    };
                    let s = &f.spectra[k];
                    let points = (0..s.density.len())
                        .map(|i| (s.frequency_hz(i), s.density[i]))
                        .collect();
                    (format!("{:?}", m.mode).to_lowercase(), colour, points)
                })
                .collect();
            let name = format!("psd_{frame}_{axis}.svg");
            crate::report::coloured_line_plot(
                &dir.join(&name),
                &format!("Passenger acceleration PSD, {frame} {axis}"),
                "frequency (Hz)",
                "PSD ((m/s^2)^2/Hz)",
                &series,
            )
            .map_err(|e| sim_core::SimError::encode(name.as_str(), e))?;
            let png = name.replace(".svg", ".png");
            crate::report::svg_to_png(&dir.join(&name), &dir.join(&png))?;
            let _ = writeln!(plots, "![{frame} {axis}]({name})");
        }
    }
    let report = format!(
        "# Passenger sway\n\nThe passenger body's acceleration in each mode on the two slope sub-terrains \
         (`docs/design.md`, \"Sway analysis\"): Welch spectra averaged over the environments, and the \
         ISO 2631-1 comfort figures. Each episode's first {settle:.1} s (the drop onto the ground and \
         its settling) are left out. `world` is the reference's analysis (world-frame acceleration); \
         `seat` is the specific force in the chair's frame, as a seat accelerometer measures it.\n\n\
         {table}\n## Spectra (walking red, wheeled blue)\n\n{plots}\nData: `sway.csv` (the averaged \
         spectra), `sway.json`.\n"
    );
    write("report.md", &report)?;
    crate::html::write_report(dir, "Passenger sway", &report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_track_too_short_for_a_spectrum_counts_as_an_episode_only() {
        // 20 s of a 1 Hz sway in x, and an episode that fell before its record began.
        let sway = Track {
            position_m: (0..1000)
                .map(|i| {
                    [
                        0.05 * (std::f64::consts::TAU * i as f64 / 50.0).sin(),
                        0.0,
                        1.0,
                    ]
                })
                .collect(),
            orientation: vec![[0.0, 0.0, 0.0, 1.0]; 1000],
            fell: false,
        };
        let fallen = Track {
            fell: true,
            ..Track::default()
        };
        let cfg = SwayConfig::reference(2, 1);
        let m = analyse(LocomotionMode::Wheeled, &[sway, fallen.clone()], &cfg);
        assert_eq!((m.episodes, m.falls, m.measured_episodes), (2, 1, 1));
        let x = &m.world.axes[0];
        assert!((x.dominant_hz - 1.0).abs() < 0.05, "{}", x.dominant_hz);
        assert!(x.band_power_m2_s4 > 0.0);
        // When every episode fell in its settle there is nothing to judge: no figure, no comfort.
        let none = analyse(LocomotionMode::Wheeled, &[fallen.clone(), fallen], &cfg);
        assert_eq!(none.measured_episodes, 0);
        let table = markdown_table(&[none]);
        assert!(
            table.contains("| Wheeled | world | 2 (0) | 2 | - | not measured"),
            "{table}"
        );
        assert!(!table.contains("not uncomfortable"), "{table}");
    }

    #[test]
    fn the_seat_frame_of_a_level_robot_at_rest_feels_gravity_up() {
        let track = Track {
            position_m: vec![[0.0, 0.0, 1.0]; 10],
            orientation: vec![[0.0, 0.0, 0.0, 1.0]; 10],
            fell: false,
        };
        let seat = track.seat_acceleration();
        assert!(seat[2].iter().all(|a| (a - GRAVITY_M_S2).abs() < 1e-12));
        // Yawed 90 degrees: a world +x vector is body -y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let b = rotate_inverse([0.0, 0.0, h, h], [1.0, 0.0, 0.0]);
        assert!((b[0]).abs() < 1e-12 && (b[1] + 1.0).abs() < 1e-12, "{b:?}");
    }
}
