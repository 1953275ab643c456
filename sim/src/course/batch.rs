//! The long course over a batch of seeds (`cargo run --release -p sim -- --scenario course --seeds
//! 1..50`): how each run ended, where the falls were, the progress and the goal times, and the
//! table a reader compares policies by.

use std::fmt;
use std::ops::RangeInclusive;

use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use rayon::prelude::*;

use super::{CourseEnd, CourseSummary};
use crate::scenario::{Fall, RunOptions, ScenarioKind, StopEvent, Summary, run};
use sim_core::closed_loop::FallCause;
use sim_core::terrain::SubTerrain;

use crate::table::{count_by_name, csv_of, name_counts, rounded};
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;

/// One run of a course batch: its seed, how it went on the course, and its fall if any.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CourseRun {
    /// The run's seed.
    pub seed: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Transformations the mode manager completed.
    pub transformations: u32,
    /// The course's part of its summary.
    pub course: CourseSummary,
    /// Its fall, if it fell.
    pub fall: Option<Fall>,
    /// The fail-safe's first stop, if it stopped.
    pub first_stop: Option<StopEvent>,
}

impl CourseRun {
    /// The course's part of `summary` (`None` for another scenario's).
    pub fn of(summary: &Summary) -> Option<Self> {
        Some(Self {
            seed: summary.seed,
            time_s: summary.time_s,
            transformations: summary.transformations,
            course: summary.course.clone()?,
            fall: summary.fall,
            first_stop: summary.first_stop,
        })
    }
}

/// The course runs of a batch, in seed order.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CourseBatch {
    /// One run per seed.
    pub runs: Vec<CourseRun>,
    /// Per run, its progress along +y from the start at every whole second until it ended, m.
    #[serde(skip)]
    pub progress_by_second_m: Vec<Vec<f32>>,
}

/// Runs the course once per seed of `seeds` (in parallel; each run is seeded, so the results do
/// not depend on the thread count), with `options` but for the seed.
pub fn run_course_batch(
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
    seeds: RangeInclusive<u64>,
    on_done: &(dyn Fn() + Sync),
) -> CourseBatch {
    let seeds: Vec<u64> = seeds.collect();
    let (runs, progress_by_second_m) = seeds
        .par_iter()
        .map(|&seed| {
            let options = RunOptions { seed, ..*options };
            let result = run(ScenarioKind::Course, model, policy, &options);
            let start_y = result.rows.first().map_or(0.0, |r| r.base_m[1]);
            let ticks_per_second = (1.0
                / (f64::from(options.physics.dt_s) * f64::from(options.physics.substeps)))
            .round() as usize;
            let progress = result
                .rows
                .iter()
                .step_by(ticks_per_second.max(1))
                .map(|r| r.base_m[1] - start_y)
                .collect();
            on_done();
            let run =
                CourseRun::of(&result.summary).expect("a course run has the course's summary");
            (run, progress)
        })
        .unzip();
    CourseBatch {
        runs,
        progress_by_second_m,
    }
}

/// Parses `A..B` (both included; `A..=B` too) into a range of seeds.
pub fn parse_seeds(text: &str) -> Result<RangeInclusive<u64>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("seeds {text:?}: expected A..B"))?;
    let b = b.strip_prefix('=').unwrap_or(b);
    let parse = |v: &str| {
        v.trim()
            .parse::<u64>()
            .map_err(|e| format!("seeds {text:?}: {e}"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if a > b {
        return Err(format!("seeds {text:?}: the first is after the last"));
    }
    Ok(a..=b)
}

impl CourseBatch {
    /// Runs that crossed the goal line without a fall.
    pub fn successes(&self) -> usize {
        self.count(CourseEnd::Goal)
    }

    /// Runs that ended as `end`.
    pub fn count(&self, end: CourseEnd) -> usize {
        self.runs.iter().filter(|s| s.course.end == end).count()
    }

    /// Falls per sub-terrain and mode, most first (ties by name).
    pub fn falls_by_terrain(&self) -> Vec<(String, usize)> {
        count_by_name(
            self.runs
                .iter()
                .filter(|s| s.course.end == CourseEnd::Fell)
                .map(|s| {
                    format!(
                        "{} {}",
                        s.course
                            .fall_terrain
                            .map_or("past the tiles".to_string(), |t| format!("{t:?}")),
                        mode_name(s.fall.map(|f| f.mode))
                    )
                }),
        )
    }

    /// Mean progress along the course, m.
    pub fn mean_progress_m(&self) -> f32 {
        let p: Vec<f32> = self.runs.iter().map(|s| s.course.progress_m).collect();
        p.iter().sum::<f32>() / p.len().max(1) as f32
    }

    /// Mean goal-crossing time of the successful runs, s (`None` without one).
    pub fn mean_goal_time_s(&self) -> Option<f64> {
        let t: Vec<f64> = self
            .runs
            .iter()
            .filter(|s| s.course.end == CourseEnd::Goal)
            .filter_map(|s| s.course.goal_time_s)
            .collect();
        (!t.is_empty()).then(|| t.iter().sum::<f64>() / t.len() as f64)
    }

    /// Per difficulty row of the course (0-9: difficulty 0-0.1, ..., 0.9-1), the runs that reached
    /// the goal and the runs in all.
    pub fn goals_by_row(&self) -> [(usize, usize); 10] {
        let mut rows = [(0, 0); 10];
        for s in &self.runs {
            let row = ((s.course.difficulty * 10.0) as usize).min(9);
            rows[row].1 += 1;
            if s.course.success() {
                rows[row].0 += 1;
            }
        }
        rows
    }

    /// The runs that stopped in a latched safe stop, counted by the condition that raised the stop,
    /// most first (ties by name).
    pub fn stops_by_reason(&self) -> Vec<(String, usize)> {
        count_by_name(
            self.runs
                .iter()
                .filter(|s| s.course.end == CourseEnd::Stopped)
                .map(|s| s.first_stop.map_or("-".into(), |t| t.reason_name())),
        )
    }

    /// The falls that came after the fail-safe had stopped the robot, counted by the condition
    /// that raised the stop, most first (ties by name).
    pub fn falls_after_a_stop(&self) -> Vec<(String, usize)> {
        count_by_name(
            self.runs
                .iter()
                .filter_map(|s| match (s.fall, s.first_stop) {
                    (Some(fall), Some(stop)) if stop.time_s <= fall.time_s => {
                        Some(stop.reason_name())
                    }
                    _ => None,
                }),
        )
    }

    /// Falls per cause (the first test of the fall check that held), most first.
    pub fn falls_by_cause(&self) -> Vec<(FallCause, usize)> {
        let mut by: Vec<(FallCause, usize)> = Vec::new();
        for cause in self.runs.iter().filter_map(|s| s.fall.map(|f| f.cause)) {
            match by.iter_mut().find(|(c, _)| *c == cause) {
                Some((_, n)) => *n += 1,
                None => by.push((cause, 1)),
            }
        }
        by.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        by
    }

    /// The runs that transformed more often than they crossed area thresholds (a selector that
    /// flaps between modes), and the mean transformations per run.
    pub fn flapping_runs(&self) -> (usize, f64) {
        let mut flapping = 0;
        let mut total = 0usize;
        for s in &self.runs {
            let start = sim_core::terrain::COURSE_START_Y_M;
            let crossed = super::thresholds_between(start, start + s.course.progress_m);
            total += s.course.switches.len();
            if s.course.switches.len() > crossed {
                flapping += 1;
            }
        }
        (flapping, total as f64 / self.runs.len().max(1) as f64)
    }

    /// Over every run's transformations into `to`: their starts' distances past the nearest
    /// threshold and their durations, each at the median, the 90th percentile and the maximum (m,
    /// s), and how many (`None` without one).
    pub fn switch_quantiles(&self, to: LocomotionMode) -> Option<([f64; 3], [f64; 3], usize)> {
        let switches: Vec<&super::ModeSwitch> = self
            .runs
            .iter()
            .flat_map(|s| &s.course.switches)
            .filter(|w| w.to == to)
            .collect();
        let n = switches.len();
        let at = quantiles(
            switches
                .iter()
                .map(|w| f64::from(w.from_threshold_m))
                .collect(),
        )?;
        let took = quantiles(switches.iter().filter_map(|w| w.duration_s).collect())?;
        Some((at, took, n))
    }

    /// The goal times of the successful runs at the median, the 90th percentile and the maximum, s
    /// (nearest rank; `None` without a successful run).
    pub fn goal_time_quantiles_s(&self) -> Option<[f64; 3]> {
        quantiles(
            self.runs
                .iter()
                .filter(|s| s.course.end == CourseEnd::Goal)
                .filter_map(|s| s.course.goal_time_s)
                .collect(),
        )
    }

    /// The seat's vibration total over the `mode` areas' rides of every run
    /// ([`crate::comfort::course`]) at the median, the 90th percentile and the maximum, m/s^2, and
    /// how many rides (`None` without one).
    pub fn area_ride_quantiles_m_s2(&self, mode: LocomotionMode) -> Option<([f64; 3], usize)> {
        let a_v: Vec<f64> = self
            .runs
            .iter()
            .flat_map(|s| &s.course.ride)
            .filter(|r| r.mode == mode)
            .map(|r| r.a_v_m_s2)
            .collect();
        let n = a_v.len();
        quantiles(a_v).map(|q| (q, n))
    }

    /// The `n` worst runs, to replay with `--seed`: the runs that did not reach the goal, least
    /// progress first, then the slowest goals (ties by seed).
    pub fn worst_runs(&self, n: usize) -> Vec<&CourseRun> {
        let mut runs: Vec<&CourseRun> = self.runs.iter().collect();
        let key = |s: &CourseRun| {
            let goal = s.course.end == CourseEnd::Goal;
            let score = if goal {
                -s.course.goal_time_s.unwrap_or(0.0)
            } else {
                f64::from(s.course.progress_m) - 1e6
            };
            (score, s.seed)
        };
        runs.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.total_cmp(&kb.0).then(ka.1.cmp(&kb.1))
        });
        runs.truncate(n);
        runs
    }

    /// One CSV row per run: seed, the course's difficulty, end, goal time, progress, the fall's
    /// time, place, terrain, mode, state and cause, simulated time.
    pub fn to_csv(&self) -> String {
        csv_of(self.runs.iter().map(|s| CourseRecord {
            seed: s.seed,
            difficulty: rounded(f64::from(s.course.difficulty), 3),
            end: end_name(Some(s.course.end)),
            goal_time_s: s.course.goal_time_s.map(|t| rounded(t, 2)),
            progress_m: rounded(f64::from(s.course.progress_m), 2),
            fall_time_s: s.fall.map(|f| rounded(f.time_s, 2)),
            fall_y_m: s.fall.map(|f| rounded(f64::from(f.base_xy_m[1]), 2)),
            fall_terrain: s.course.fall_terrain,
            fall_mode: s.fall.map_or("", |f| mode_name(Some(f.mode))),
            fall_driven_by: s.fall.map_or("", |f| state_name(Some(f.state))),
            fall_cause: s.fall.map_or("", |f| f.cause.name()),
            stop_time_s: s.first_stop.map(|t| rounded(t.time_s, 2)),
            stop_reason: s.first_stop.map_or(String::new(), |t| t.reason_name()),
            time_s: s.time_s,
        }))
    }
}

/// A run as a row of the course batch's `batch.csv`.
#[derive(serde::Serialize)]
struct CourseRecord {
    seed: u64,
    difficulty: f64,
    end: &'static str,
    goal_time_s: Option<f64>,
    progress_m: f64,
    fall_time_s: Option<f64>,
    fall_y_m: Option<f64>,
    fall_terrain: Option<SubTerrain>,
    fall_mode: &'static str,
    fall_driven_by: &'static str,
    fall_cause: &'static str,
    stop_time_s: Option<f64>,
    stop_reason: String,
    time_s: f64,
}

/// The median, the 90th percentile and the maximum of `values` (nearest rank; `None` when empty).
fn quantiles(mut values: Vec<f64>) -> Option<[f64; 3]> {
    values.sort_by(f64::total_cmp);
    let rank =
        |q: f64| values[((q * values.len() as f64).ceil() as usize).clamp(1, values.len()) - 1];
    (!values.is_empty()).then(|| [rank(0.5), rank(0.9), rank(1.0)])
}

fn mode_name(mode: Option<LocomotionMode>) -> &'static str {
    match mode {
        Some(LocomotionMode::Walking) => "walking",
        Some(LocomotionMode::Wheeled) => "wheeled",
        None => "-",
    }
}

/// A fall's controller state in words (`-` for none).
fn state_name(state: Option<ModeState>) -> &'static str {
    state.map_or("-", crate::report::state_name)
}

fn end_name(end: Option<CourseEnd>) -> &'static str {
    match end {
        Some(CourseEnd::Goal) => "goal",
        Some(CourseEnd::Fell) => "fell",
        Some(CourseEnd::Stopped) => "stopped",
        Some(CourseEnd::TimeLimit) => "time limit",
        None => "-",
    }
}

/// How a run ended, for the worst-runs list.
fn ending(s: &CourseRun) -> String {
    match s.course.end {
        CourseEnd::Goal => format!("goal at {:.1} s", s.course.goal_time_s.unwrap_or(0.0)),
        CourseEnd::Fell => format!(
            "fell at {:.1} s, {}, {} ({})",
            s.fall.map_or(0.0, |f| f.time_s),
            s.course
                .fall_terrain
                .map_or("past the tiles".into(), |k| format!("{k:?}")),
            mode_name(s.fall.map(|f| f.mode)),
            s.fall.map_or("-", |f| f.cause.name())
        ),
        CourseEnd::Stopped => format!(
            "stopped at {:.1} s ({})",
            s.first_stop.map_or(0.0, |t| t.time_s),
            s.first_stop.map_or("-".into(), |t| t.reason_name())
        ),
        other => end_name(Some(other)).into(),
    }
}

impl CourseBatch {
    /// The batch's figures without the per-seed table.
    pub fn figures(&self) -> BatchFigures<'_> {
        BatchFigures(self)
    }
}

/// [`CourseBatch::figures`]'s display.
pub struct BatchFigures<'a>(&'a CourseBatch);

impl fmt::Display for CourseBatch {
    /// The per-seed table, then the batch's figures.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_seed_table(f)?;
        writeln!(f)?;
        write!(f, "{}", self.figures())
    }
}

impl CourseBatch {
    /// The per-seed table alone (markdown).
    pub fn seed_table(&self) -> String {
        struct Table<'a>(&'a CourseBatch);
        impl fmt::Display for Table<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.write_seed_table(f)
            }
        }
        Table(self).to_string()
    }

    fn write_seed_table(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "| seed | difficulty | end | goal time s | progress m | fall: time s, y m, terrain, mode, driven by | first stop: time s, reason |"
        )?;
        writeln!(f, "|---|---|---|---|---|---|---|")?;
        for s in &self.runs {
            let fall = match s.fall {
                Some(fall) => format!(
                    "{:.1}, {:.1}, {}, {}, {}",
                    fall.time_s,
                    fall.base_xy_m[1],
                    s.course
                        .fall_terrain
                        .map_or("past the tiles".into(), |k| format!("{k:?}")),
                    mode_name(Some(fall.mode)),
                    state_name(Some(fall.state))
                ),
                None => "-".into(),
            };
            let stop = s.first_stop.map_or("-".into(), |t| {
                format!("{:.1}, {}", t.time_s, t.reason_name())
            });
            writeln!(
                f,
                "| {} | {:.2} | {} | {} | {:.1} | {fall} | {stop} |",
                s.seed,
                s.course.difficulty,
                end_name(Some(s.course.end)),
                s.course
                    .goal_time_s
                    .map_or("-".into(), |t| format!("{t:.1}")),
                s.course.progress_m,
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for BatchFigures<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let batch = self.0;
        let n = batch.runs.len();
        writeln!(f, "goal without a fall  {} of {n}", batch.successes())?;
        let falls: Vec<String> = batch
            .falls_by_terrain()
            .iter()
            .map(|(t, c)| format!("{t} {c}"))
            .collect();
        writeln!(
            f,
            "falls                {}{}",
            batch.count(CourseEnd::Fell),
            if falls.is_empty() {
                String::new()
            } else {
                format!(" ({})", falls.join(", "))
            }
        )?;
        let causes: Vec<String> = batch
            .falls_by_cause()
            .iter()
            .map(|(c, n)| format!("{} {n}", c.name()))
            .collect();
        if !causes.is_empty() {
            writeln!(f, "falls by cause       {}", causes.join(", "))?;
        }
        let after = batch.falls_after_a_stop();
        writeln!(
            f,
            "falls after a stop   {} (raised by {})",
            after.iter().map(|(_, n)| n).sum::<usize>(),
            name_counts(&after)
        )?;
        writeln!(
            f,
            "stopped              {} (a latched safe stop: {})",
            batch.count(CourseEnd::Stopped),
            name_counts(&batch.stops_by_reason())
        )?;
        writeln!(
            f,
            "time limit           {}",
            batch.count(CourseEnd::TimeLimit)
        )?;
        let by_row: Vec<String> = batch
            .goals_by_row()
            .iter()
            .map(|&(goals, runs)| format!("{goals}/{runs}"))
            .collect();
        writeln!(
            f,
            "goals by difficulty  {} (rows 0-9: difficulty 0-0.1, ..., 0.9-1)",
            by_row.join(" ")
        )?;
        writeln!(
            f,
            "mean progress        {:.1} m of 64",
            batch.mean_progress_m()
        )?;
        writeln!(
            f,
            "mean goal time       {}",
            batch
                .mean_goal_time_s()
                .map_or("- (no run reached the goal)".into(), |t| format!(
                    "{t:.1} s"
                ))
        )?;
        if let Some([median, p90, max]) = batch.goal_time_quantiles_s() {
            writeln!(
                f,
                "goal time            median {median:.1} s, 90th percentile {p90:.1} s, max {max:.1} s"
            )?;
        }
        let (flapping, per_run) = batch.flapping_runs();
        writeln!(
            f,
            "transformations      {per_run:.2} per run; {flapping} runs with more than the thresholds they crossed"
        )?;
        for to in [LocomotionMode::Walking, LocomotionMode::Wheeled] {
            if let Some(([at, at90, at_max], [took, took90, took_max], n)) =
                batch.switch_quantiles(to)
            {
                writeln!(
                    f,
                    "into {:<15} {n}: started {at:+.2} m past the nearest threshold (90th percentile {at90:+.2}, max {at_max:+.2}), took {took:.1} s (90th percentile {took90:.1}, max {took_max:.1})",
                    mode_name(Some(to)),
                )?;
            }
        }
        for mode in [LocomotionMode::Wheeled, LocomotionMode::Walking] {
            if let Some(([median, p90, max], n)) = batch.area_ride_quantiles_m_s2(mode) {
                writeln!(
                    f,
                    "seat a_v, {:<10} median {median:.2}, 90th percentile {p90:.2}, max {max:.2} m/s^2 over {n} area rides (start and stop included)",
                    mode_name(Some(mode)),
                )?;
            }
        }
        let worst: Vec<String> = batch
            .worst_runs(WORST_LISTED)
            .iter()
            .map(|s| {
                format!(
                    "  seed {} (difficulty {:.2}): {}",
                    s.seed,
                    s.course.difficulty,
                    ending(s)
                )
            })
            .collect();
        write!(f, "worst runs (replay with --seed N)\n{}", worst.join("\n"))
    }
}

/// How many runs [`BatchFigures`] lists as the worst.
pub const WORST_LISTED: usize = 10;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_an_inclusive_range() {
        assert_eq!(parse_seeds("1..50"), Ok(1..=50));
        assert_eq!(parse_seeds("3..=3"), Ok(3..=3));
        assert!(parse_seeds("5..2").is_err());
        assert!(parse_seeds("7").is_err());
        assert!(parse_seeds("a..b").is_err());
    }

    fn run(seed: u64, end: CourseEnd, fall_s: Option<f64>, stop: Option<StopEvent>) -> CourseRun {
        CourseRun {
            seed,
            time_s: 100.0,
            transformations: 0,
            course: CourseSummary {
                difficulty: 0.9,
                progress_m: 30.0,
                end,
                goal_time_s: None,
                fall_terrain: None,
                mode_agreement: Vec::new(),
                ride: Vec::new(),
                switches: Vec::new(),
            },
            fall: fall_s.map(|time_s| Fall {
                time_s,
                cause: FallCause::Tilt,
                base_xy_m: [0.0, 0.0],
                mode: LocomotionMode::Walking,
                state: ModeState::SafeStop,
            }),
            first_stop: stop,
        }
    }

    #[test]
    fn stops_are_counted_by_what_raised_them_and_only_before_a_fall() {
        use controller::failsafe::Condition;
        let stop = |time_s, reason| Some(StopEvent { time_s, reason });
        let batch = CourseBatch {
            runs: vec![
                run(
                    1,
                    CourseEnd::Fell,
                    Some(50.0),
                    stop(49.5, Some(Condition::TiltExcessive)),
                ),
                run(
                    2,
                    CourseEnd::Fell,
                    Some(50.0),
                    stop(49.0, Some(Condition::TiltExcessive)),
                ),
                // A stop raised after the fall check held does not make it a fall after a stop.
                run(
                    3,
                    CourseEnd::Fell,
                    Some(50.0),
                    stop(50.5, Some(Condition::Fallen)),
                ),
                run(4, CourseEnd::Fell, Some(50.0), None),
                run(
                    5,
                    CourseEnd::Stopped,
                    None,
                    stop(20.0, Some(Condition::JointStuck)),
                ),
                run(6, CourseEnd::Stopped, None, stop(30.0, None)),
                run(7, CourseEnd::Goal, None, None),
            ],
            progress_by_second_m: Vec::new(),
        };
        assert_eq!(
            batch.falls_after_a_stop(),
            [("TiltExcessive".to_string(), 2)]
        );
        assert_eq!(
            batch.stops_by_reason(),
            [("JointStuck".to_string(), 1), ("unreported".to_string(), 1)]
        );
        assert_eq!(
            batch.falls_by_terrain(),
            [("past the tiles walking".to_string(), 4)]
        );
        let figures = batch.figures().to_string();
        assert!(figures.contains("falls after a stop   2 (raised by TiltExcessive 2)"));
        assert!(figures.contains("stopped              2 (a latched safe stop: JointStuck 1"));
        assert!(batch.to_csv().contains(",20.0,JointStuck,"));
    }
}
