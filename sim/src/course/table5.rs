//! The paper's Table 5 (`cargo run --release -p sim -- table5 --runs 100`): the long course driven
//! four ways, over the same seeds (`docs/design.md`, "The long course").
//!
//! The reference repository records only the base speed (1.0 m/s); the accelerated speed here is
//! [`ACCELERATED_SPEED_M_S`], 1.5 times the base.

use std::fmt::Write as _;
use std::ops::RangeInclusive;
use std::path::Path;

use super::{COURSE_SPEED_M_S, COURSE_TIME_LIMIT_S, CourseEnd, CourseOptions};
use crate::course::batch::{CourseBatch, run_course_batch};
use crate::report::{ColouredSeries, coloured_line_plot, svg_to_png};
use crate::scenario::RunOptions;
use crate::table::{csv_of, rounded};
use sim_core::SimError;
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;

/// The accelerated speed of the Table 5 scenarios, m/s: 1.5 times the reference's base speed. The
/// paper does not give its figure; 1.5 m/s is a brisk powered-wheelchair speed (the usual limit of
/// an indoor chair is about 1.7 m/s), half again the base, and above the 1.0 m/s the policies were
/// trained to: the accelerated rows measure how far they carry beyond it.
pub const ACCELERATED_SPEED_M_S: f32 = 1.5;

/// One way of driving the course.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    /// Name in the table.
    pub name: &'static str,
    /// How the course is driven.
    pub course: CourseOptions,
}

/// The paper's four scenarios, in its order, and the robot choosing its own mode at the second's
/// speeds (not in the paper: its future work).
pub const SCENARIOS: [Scenario; 5] = [
    Scenario {
        name: "walking only",
        course: CourseOptions {
            walking_speed_m_s: COURSE_SPEED_M_S,
            wheeled_speed_m_s: COURSE_SPEED_M_S,
            walking_only: true,
            autonomous: false,
        },
    },
    Scenario {
        name: "walking + wheeled",
        course: CourseOptions::REFERENCE,
    },
    Scenario {
        name: "wheeled accelerated",
        course: CourseOptions {
            walking_speed_m_s: COURSE_SPEED_M_S,
            wheeled_speed_m_s: ACCELERATED_SPEED_M_S,
            walking_only: false,
            autonomous: false,
        },
    },
    Scenario {
        name: "both accelerated",
        course: CourseOptions {
            walking_speed_m_s: ACCELERATED_SPEED_M_S,
            wheeled_speed_m_s: ACCELERATED_SPEED_M_S,
            walking_only: false,
            autonomous: false,
        },
    },
    Scenario {
        name: "autonomous",
        course: CourseOptions {
            autonomous: true,
            ..CourseOptions::REFERENCE
        },
    },
];

/// One scenario's batch.
#[derive(Clone, Debug)]
pub struct ScenarioResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Its runs.
    pub batch: CourseBatch,
}

impl ScenarioResult {
    /// Mean mode changes per run.
    pub fn mean_transformations(&self) -> f64 {
        let runs = &self.batch.runs;
        runs.iter()
            .map(|s| f64::from(s.transformations))
            .sum::<f64>()
            / runs.len().max(1) as f64
    }

    /// The falls per area in words, most first (`-` for none).
    pub fn falls_text(&self) -> String {
        let falls = self.batch.falls_by_terrain();
        if falls.is_empty() {
            return "-".into();
        }
        falls
            .iter()
            .map(|(t, c)| format!("{t} {c}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Runs every scenario of [`SCENARIOS`] over `seeds` with `options` (its course options replaced),
/// each scenario a parallel batch. Each run is seeded, so the table does not depend on the thread
/// count.
pub fn run_table5(
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
    seeds: RangeInclusive<u64>,
    on_done: &(dyn Fn() + Sync),
) -> Vec<ScenarioResult> {
    SCENARIOS
        .iter()
        .map(|&scenario| ScenarioResult {
            scenario,
            batch: run_course_batch(
                model,
                policy,
                &RunOptions {
                    course: scenario.course,
                    ..*options
                },
                seeds.clone(),
                on_done,
            ),
        })
        .collect()
}

/// The table as Markdown, the paper's columns first.
pub fn markdown(results: &[ScenarioResult]) -> String {
    let mut s = String::from(
        "| scenario | walking m/s | wheeled m/s | success | falls | where | stopped | mean travel m | mean goal time s | transformations per run |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let b = &r.batch;
        let wheeled = if r.scenario.course.walking_only {
            "-".to_string()
        } else {
            format!("{:.1}", r.scenario.course.wheeled_speed_m_s)
        };
        let _ = writeln!(
            s,
            "| {} | {:.1} | {wheeled} | {}/{} | {} | {} | {} | {:.1} | {} | {:.1} |",
            r.scenario.name,
            r.scenario.course.walking_speed_m_s,
            b.successes(),
            b.runs.len(),
            b.count(CourseEnd::Fell),
            r.falls_text(),
            b.count(CourseEnd::Stopped),
            b.mean_progress_m(),
            b.mean_goal_time_s()
                .map_or("-".into(), |t| format!("{t:.1}")),
            r.mean_transformations(),
        );
    }
    s
}

/// The table as CSV.
pub fn csv(results: &[ScenarioResult]) -> String {
    csv_of(results.iter().map(|r| {
        let (b, c) = (&r.batch, r.scenario.course);
        Table5Record {
            scenario: r.scenario.name,
            walking_speed_m_s: c.walking_speed_m_s,
            wheeled_speed_m_s: c.wheeled_speed_m_s,
            walking_only: c.walking_only,
            autonomous: c.autonomous,
            runs: b.runs.len(),
            successes: b.successes(),
            falls: b.count(CourseEnd::Fell),
            stopped: b.count(CourseEnd::Stopped),
            time_limit: b.count(CourseEnd::TimeLimit),
            mean_travel_m: rounded(f64::from(b.mean_progress_m()), 3),
            mean_goal_time_s: b.mean_goal_time_s().map(|t| rounded(t, 3)),
            mean_transformations: rounded(r.mean_transformations(), 3),
            falls_where: r.falls_text(),
        }
    }))
}

/// A scenario as a row of `table5.csv`.
#[derive(serde::Serialize)]
struct Table5Record {
    scenario: &'static str,
    walking_speed_m_s: f32,
    wheeled_speed_m_s: f32,
    walking_only: bool,
    autonomous: bool,
    runs: usize,
    successes: usize,
    falls: usize,
    stopped: usize,
    time_limit: usize,
    mean_travel_m: f64,
    mean_goal_time_s: Option<f64>,
    mean_transformations: f64,
    falls_where: String,
}

/// The mean progress over a scenario's runs at each whole second, m: a run that has ended holds its
/// last progress.
pub fn mean_progress_by_second_m(batch: &CourseBatch) -> Vec<(f64, f64)> {
    let seconds = COURSE_TIME_LIMIT_S as usize;
    let longest = batch
        .progress_by_second_m
        .iter()
        .map(Vec::len)
        .max()
        .unwrap_or(0)
        .min(seconds + 1);
    (0..longest)
        .map(|t| {
            let sum: f64 = batch
                .progress_by_second_m
                .iter()
                .map(|p| f64::from(p.get(t).or(p.last()).copied().unwrap_or(0.0)))
                .sum();
            (
                t as f64,
                sum / batch.progress_by_second_m.len().max(1) as f64,
            )
        })
        .collect()
}

/// Writes `table5.md`, `table5.csv`, `progress.svg` / `.png` (mean progress against time per
/// scenario) and `report.md` into `dir`.
pub fn write_report(dir: &Path, results: &[ScenarioResult], policy: &Path) -> Result<(), SimError> {
    use plotters::style::{Palette, Palette99};
    sim_core::error::create_dir(dir)?;
    let table = markdown(results);
    sim_core::error::write_file(&dir.join("table5.md"), &table)?;
    sim_core::error::write_file(&dir.join("table5.csv"), csv(results))?;
    let series: Vec<ColouredSeries> = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let (red, green, blue) = Palette99::COLORS[i];
            (
                r.scenario.name.to_string(),
                plotters::style::RGBAColor(red, green, blue, 1.0),
                mean_progress_by_second_m(&r.batch),
            )
        })
        .collect();
    coloured_line_plot(
        &dir.join("progress.svg"),
        "Long course: mean progress",
        "time (s)",
        "progress along the course (m)",
        &series,
    )
    .map_err(|e| SimError::encode("progress.svg", e))?;
    svg_to_png(&dir.join("progress.svg"), &dir.join("progress.png"))?;
    let runs = results.first().map_or(0, |r| r.batch.runs.len());
    let report = format!(
        "# Long course: the paper's Table 5\n\n{runs} seeded runs per scenario with `{}`; the same seeds, \
         so the same difficulty rows and passengers, in every scenario. Success: the goal line (64 m on) \
         crossed without a fall within {COURSE_TIME_LIMIT_S} s. The accelerated speed is \
         {ACCELERATED_SPEED_M_S} m/s, 1.5 times the base (the paper does not give its own).\n\n{table}\n\
         ![mean progress](progress.svg)\n\nData: `table5.csv`.\n",
        sim_core::policy_io::shown_path(policy)
    );
    sim_core::error::write_file(&dir.join("report.md"), &report)?;
    crate::html::write_report(dir, "Long course: the paper's Table 5", &report)
}
