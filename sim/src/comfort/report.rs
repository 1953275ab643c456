//! The comfort protocol's report: the figures per condition (the mean over the seeds), the targets,
//! the wheelchair figures beside them, each ride's row, and a plot of each condition's weighted
//! seat acceleration (`sim comfort`).

use std::fmt::Write as _;
use std::path::Path;

use super::figures::RideFigures;
use super::iso2631::{AxisExposure, SeatExposure, W_D, W_K};
use super::protocol::{Condition, PROTOCOL};
use super::ride::{Ride, RideEnd};
use super::targets::{JERK_TARGETS, TARGETS, WHEELCHAIR_FIGURES, check};
use sim_core::SimError;
use sim_core::error::{create_dir, write_file};

/// The mean of `rides`' figures (one condition): every number averaged, the seed 0, the end the
/// worst any ride had (a fall, a stop, the time limit, done). `None` for no rides.
pub fn mean_figures(rides: &[RideFigures]) -> Option<RideFigures> {
    let first = rides.first()?;
    let n = rides.len() as f64;
    let mean = |f: &dyn Fn(&RideFigures) -> f64| rides.iter().map(f).sum::<f64>() / n;
    let axis = |k: usize| AxisExposure {
        rms_m_s2: mean(&|r| r.exposure.axes[k].rms_m_s2),
        peak_m_s2: mean(&|r| r.exposure.axes[k].peak_m_s2),
        crest_factor: mean(&|r| r.exposure.axes[k].crest_factor),
        mtvv_m_s2: mean(&|r| r.exposure.axes[k].mtvv_m_s2),
        vdv_m_s1_75: mean(&|r| r.exposure.axes[k].vdv_m_s1_75),
        duration_s: mean(&|r| r.exposure.axes[k].duration_s),
    };
    let exposure = SeatExposure {
        axes: [axis(0), axis(1), axis(2)],
        total_m_s2: mean(&|r| r.exposure.total_m_s2),
        total_vdv_m_s1_75: mean(&|r| r.exposure.total_vdv_m_s1_75),
    };
    let worst = [RideEnd::Fell, RideEnd::Stopped, RideEnd::TimeLimit]
        .into_iter()
        .find(|e| rides.iter().any(|r| r.end == *e))
        .unwrap_or(RideEnd::Done);
    Some(RideFigures {
        condition: first.condition,
        seed: 0,
        end: worst,
        duration_s: mean(&|r| r.duration_s),
        mean_speed_m_s: mean(&|r| r.mean_speed_m_s),
        comfort: exposure.comfort(),
        needs_additional_methods: rides.iter().any(|r| r.needs_additional_methods),
        exposure,
        peak_jerk_m_s3: mean(&|r| r.peak_jerk_m_s3),
        max_roll_pitch_rad: [
            mean(&|r| r.max_roll_pitch_rad[0]),
            mean(&|r| r.max_roll_pitch_rad[1]),
        ],
    })
}

fn condition_of(name: &str) -> Option<&'static Condition> {
    PROTOCOL.iter().find(|c| c.name == name)
}

/// The per-condition table (means over the seeds), Markdown.
pub fn markdown_table(figures: &[RideFigures]) -> String {
    let mut s = String::from(
        "| condition | mode | ground | speed asked / ridden m/s | record s | rides (done) | a_w x | a_w y | a_w z | a_v m/s^2 | ISO 2631-1 Annex C | crest (largest axis) | MTVV / a_w (largest) | VDV m/s^1.75 | peak jerk m/s^3 | seat roll / pitch rad |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &PROTOCOL {
        let rides: Vec<RideFigures> = figures
            .iter()
            .filter(|f| f.condition == c.name)
            .cloned()
            .collect();
        let Some(m) = mean_figures(&rides) else {
            continue;
        };
        let done = rides.iter().filter(|r| r.end == RideEnd::Done).count();
        let a = m.exposure.axes;
        let crest = a.iter().map(|x| x.crest_factor).fold(0.0, f64::max);
        let mtvv = a
            .iter()
            .map(|x| {
                if x.rms_m_s2 > 0.0 {
                    x.mtvv_m_s2 / x.rms_m_s2
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "| {} | {:?} | {} | {:.1} / {:.2} | {:.1} | {} ({done}) | {:.3} | {:.3} | {:.3} | **{:.3}** | {} | {:.1} | {:.2} | {:.2} | {:.1} | {:.3} / {:.3} |",
            c.name,
            c.mode,
            c.ground.name(),
            c.speed_m_s,
            m.mean_speed_m_s,
            m.duration_s,
            rides.len(),
            a[0].rms_m_s2,
            a[1].rms_m_s2,
            a[2].rms_m_s2,
            m.exposure.total_m_s2,
            m.comfort,
            crest,
            mtvv,
            m.exposure.total_vdv_m_s1_75,
            m.peak_jerk_m_s3,
            m.max_roll_pitch_rad[0],
            m.max_roll_pitch_rad[1],
        );
    }
    s
}

/// The targets' table, Markdown: each target's measured value and whether it is met.
pub fn targets_table(figures: &[RideFigures]) -> String {
    let mean = |name: &str| {
        let rides: Vec<RideFigures> = figures
            .iter()
            .filter(|f| f.condition == name)
            .cloned()
            .collect();
        mean_figures(&rides)
    };
    let mut s = String::from("| condition | measured | met |\n|---|---|---|\n");
    for t in TARGETS.iter().chain(&JERK_TARGETS) {
        let (what, met) = match check(t, &mean) {
            Some((what, met)) => (what, if met { "yes" } else { "**no**" }),
            None => ("not run".to_string(), "-"),
        };
        let _ = writeln!(s, "| {} | {what} | {met} |", t.condition);
    }
    s
}

/// Points per line of a ride's plot, at most (a 120 s record has 24,000 samples).
const PLOT_POINTS: usize = 2000;

/// Writes the plot of `ride`'s weighted seat acceleration per axis, `seat_<condition>.svg`
/// (decimated to about [`PLOT_POINTS`] points a line).
fn plot_ride(dir: &Path, ride: &Ride) -> Result<String, SimError> {
    let fs = ride.sample_rate_hz;
    let series: Vec<(String, Vec<(f64, f64)>)> = (0..3)
        .map(|k| {
            let x: Vec<f64> = ride
                .samples
                .iter()
                .map(|s| f64::from(s.specific_force_m_s2[k]))
                .collect();
            let w = if k == 2 { W_K } else { W_D };
            let y = w.weighted_signal(&x, fs);
            // At most about PLOT_POINTS points a line: every k-th sample.
            let every = y.len().div_ceil(PLOT_POINTS).max(1);
            let points = y
                .iter()
                .enumerate()
                .step_by(every)
                .map(|(i, v)| (ride.window_s[0] + i as f64 / fs, *v))
                .collect();
            (format!("{} ({})", ["x", "y", "z"][k], w.name), points)
        })
        .collect();
    let name = format!("seat_{}.svg", ride.condition.name);
    crate::report::line_plot(
        &dir.join(&name),
        &format!("Weighted seat acceleration, {}", ride.condition.name),
        "time (s)",
        "a_w (m/s^2)",
        &series,
    )
    .map_err(|e| SimError::encode(name.as_str(), e))?;
    Ok(name)
}

/// Writes `report.md`, `comfort.md` (the tables), `comfort.csv` (one row per ride),
/// `comfort.json` and one plot per condition (its first seed's ride) into `dir`.
pub fn write_report(
    dir: &Path,
    figures: &[RideFigures],
    plotted: &[Ride],
    driver: &str,
) -> Result<(), SimError> {
    create_dir(dir)?;
    let table = markdown_table(figures);
    let targets = targets_table(figures);
    write_file(&dir.join("comfort.md"), format!("{table}\n{targets}"))?;
    let rows: Vec<CsvRow> = figures.iter().map(CsvRow::of).collect();
    write_file(&dir.join("comfort.csv"), crate::table::csv_of(&rows))?;
    let json =
        serde_json::to_string_pretty(figures).map_err(|e| SimError::encode("comfort.json", e))?;
    write_file(&dir.join("comfort.json"), json)?;
    let mut plots = String::new();
    for ride in plotted {
        let name = plot_ride(dir, ride)?;
        let _ = writeln!(plots, "![{}]({name})", ride.condition.name);
    }
    let mut anchors = String::from("| wheelchair figure | a_w m/s^2 |\n|---|---|\n");
    for (what, value) in WHEELCHAIR_FIGURES {
        let _ = writeln!(anchors, "| {what} | {value} |");
    }
    let seeds: std::collections::BTreeSet<u64> = figures.iter().map(|f| f.seed).collect();
    let report = format!(
        "# Ride comfort\n\nDriven by {}; seeds {:?}. The seat's specific force at every physics step, \
         weighted as ISO 2631-1 weights a seated person's vibration (`W_d` on x and y, `W_k` on z, \
         axis factors 1) over the measured part of each ride (`docs/design.md`, \"Ride comfort\"). \
         Figures are means over the seeds; `comfort.csv` has every ride.\n\n{table}\n\
         ## Targets\n\n{targets}\n## Wheelchairs\n\n{anchors}\n## Weighted seat acceleration \
         (first seed)\n\n{plots}",
        driver, seeds,
    );
    write_file(&dir.join("report.md"), &report)?;
    crate::html::write_report(dir, "Ride comfort", &report)
}

/// One ride as a CSV row.
#[derive(serde::Serialize)]
struct CsvRow {
    condition: &'static str,
    mode: String,
    ground: String,
    speed_m_s: f32,
    seed: u64,
    end: RideEnd,
    duration_s: f64,
    mean_speed_m_s: f64,
    a_w_x_m_s2: f64,
    a_w_y_m_s2: f64,
    a_w_z_m_s2: f64,
    a_v_m_s2: f64,
    crest_x: f64,
    crest_y: f64,
    crest_z: f64,
    mtvv_x_m_s2: f64,
    mtvv_y_m_s2: f64,
    mtvv_z_m_s2: f64,
    vdv_total_m_s1_75: f64,
    peak_jerk_m_s3: f64,
    max_roll_rad: f64,
    max_pitch_rad: f64,
}

impl CsvRow {
    fn of(f: &RideFigures) -> Self {
        let c = condition_of(f.condition);
        let a = f.exposure.axes;
        Self {
            condition: f.condition,
            mode: c.map_or(String::new(), |c| format!("{:?}", c.mode)),
            ground: c.map_or(String::new(), |c| c.ground.name()),
            speed_m_s: c.map_or(0.0, |c| c.speed_m_s),
            seed: f.seed,
            end: f.end,
            duration_s: f.duration_s,
            mean_speed_m_s: f.mean_speed_m_s,
            a_w_x_m_s2: a[0].rms_m_s2,
            a_w_y_m_s2: a[1].rms_m_s2,
            a_w_z_m_s2: a[2].rms_m_s2,
            a_v_m_s2: f.exposure.total_m_s2,
            crest_x: a[0].crest_factor,
            crest_y: a[1].crest_factor,
            crest_z: a[2].crest_factor,
            mtvv_x_m_s2: a[0].mtvv_m_s2,
            mtvv_y_m_s2: a[1].mtvv_m_s2,
            mtvv_z_m_s2: a[2].mtvv_m_s2,
            vdv_total_m_s1_75: f.exposure.total_vdv_m_s1_75,
            peak_jerk_m_s3: f.peak_jerk_m_s3,
            max_roll_rad: f.max_roll_pitch_rad[0],
            max_pitch_rad: f.max_roll_pitch_rad[1],
        }
    }
}
