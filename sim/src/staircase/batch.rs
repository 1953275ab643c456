//! The staircase over a batch of seeds and risers (`cargo run --release -p sim -- --scenario
//! staircase --seeds 1..200 --risers 0.15,0.18,0.23`): one row per riser with the ascents and
//! descents finished, the falls by where they happened, the stops and the time per flight.

use crate::table::{count_by_name, csv_of, name_counts, rounded};
use controller::mode::ModeState;
use std::fmt::Write as _;
use std::ops::RangeInclusive;

use rayon::prelude::*;

use super::{FlightPhase, StaircaseEnd, StaircaseOptions};
use crate::scenario::{RunOptions, ScenarioKind, Summary, run};
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;

/// The staircase runs of a batch, riser by riser, each in seed order.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StaircaseBatch {
    /// The risers, m, in the order given.
    pub risers_m: Vec<f32>,
    /// Per riser, one summary per seed.
    pub runs: Vec<Vec<Summary>>,
}

/// Runs the staircase once per riser of `risers_m` and seed of `seeds` (in parallel; each run is
/// seeded, so the results do not depend on the thread count), with `options` but for the seed and
/// the riser.
pub fn run_staircase_batch(
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
    risers_m: &[f32],
    seeds: RangeInclusive<u64>,
    on_done: &(dyn Fn() + Sync),
) -> StaircaseBatch {
    let seeds: Vec<u64> = seeds.collect();
    let jobs: Vec<(usize, u64)> = (0..risers_m.len())
        .flat_map(|r| seeds.iter().map(move |&s| (r, s)))
        .collect();
    let summaries: Vec<(usize, Summary)> = jobs
        .par_iter()
        .map(|&(r, seed)| {
            let options = RunOptions {
                seed,
                staircase: StaircaseOptions {
                    riser_m: risers_m[r],
                    ..options.staircase
                },
                ..*options
            };
            let result = run(ScenarioKind::Staircase, model, policy, &options);
            on_done();
            (r, result.summary)
        })
        .collect();
    let mut runs = vec![Vec::new(); risers_m.len()];
    for (r, s) in summaries {
        runs[r].push(s);
    }
    StaircaseBatch {
        risers_m: risers_m.to_vec(),
        runs,
    }
}

/// One riser's figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RiserRow {
    /// Riser, m.
    pub riser_m: f32,
    /// Runs.
    pub runs: usize,
    /// Runs that reached the exit without a fall.
    pub exits: usize,
    /// Ascents finished (the base from the flight's foot to the landing's edge).
    pub ascents: usize,
    /// Descents finished.
    pub descents: usize,
    /// Falls on the approach, the ascent, the landing, the descent and the exit.
    pub falls_by_phase: [usize; 5],
    /// Falls that followed a safe stop (the fail-safe drove the joints when the robot fell).
    pub falls_after_stop: usize,
    /// Runs ended by a latched safe stop.
    pub stops: usize,
    /// Runs ended by the time limit.
    pub time_limits: usize,
    /// Median time of a finished ascent, s.
    pub median_ascent_s: Option<f64>,
    /// Median time of a finished descent, s.
    pub median_descent_s: Option<f64>,
}

impl RiserRow {
    /// Falls in all.
    pub fn falls(&self) -> usize {
        self.falls_by_phase.iter().sum()
    }

    /// Falls per flight walked, up and down together, as a percentage of the flights tried
    /// (every run tries two).
    pub fn fall_percent(&self) -> f64 {
        if self.runs == 0 {
            0.0
        } else {
            100.0 * self.falls() as f64 / (2 * self.runs) as f64
        }
    }
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// A run as a row of the staircase batch's `batch.csv`.
#[derive(serde::Serialize)]
struct StaircaseRecord {
    riser_m: f32,
    tread_m: f32,
    seed: u64,
    end: &'static str,
    end_phase: &'static str,
    first_flight_s: Option<f64>,
    second_flight_s: Option<f64>,
    passenger_kg: f64,
    fall_time_s: Option<f64>,
    fall_driven_by: &'static str,
    safe_stop_ticks: u32,
    stop_time_s: Option<f64>,
    stop_reason: String,
}

impl StaircaseBatch {
    /// The figures of each riser, in order.
    pub fn rows(&self) -> Vec<RiserRow> {
        self.risers_m
            .iter()
            .zip(&self.runs)
            .map(|(&riser_m, runs)| {
                let outcomes: Vec<_> = runs.iter().filter_map(|s| s.staircase).collect();
                let climbing_first = riser_m >= 0.0;
                let (up, down): (Vec<f64>, Vec<f64>) = if climbing_first {
                    (
                        outcomes.iter().filter_map(|o| o.first_flight_s).collect(),
                        outcomes.iter().filter_map(|o| o.second_flight_s).collect(),
                    )
                } else {
                    (
                        outcomes.iter().filter_map(|o| o.second_flight_s).collect(),
                        outcomes.iter().filter_map(|o| o.first_flight_s).collect(),
                    )
                };
                let mut falls_by_phase = [0; 5];
                for o in outcomes.iter().filter(|o| o.end == StaircaseEnd::Fell) {
                    let i = match (o.end_phase, climbing_first) {
                        (FlightPhase::Approach, _) => 0,
                        (FlightPhase::FirstFlight, true) | (FlightPhase::SecondFlight, false) => 1,
                        (FlightPhase::Landing, _) => 2,
                        (FlightPhase::FirstFlight, false) | (FlightPhase::SecondFlight, true) => 3,
                        (FlightPhase::Exit, _) => 4,
                    };
                    falls_by_phase[i] += 1;
                }
                let count = |e: StaircaseEnd| outcomes.iter().filter(|o| o.end == e).count();
                RiserRow {
                    riser_m,
                    runs: runs.len(),
                    exits: count(StaircaseEnd::Exit),
                    ascents: up.len(),
                    descents: down.len(),
                    falls_by_phase,
                    falls_after_stop: outcomes
                        .iter()
                        .filter(|o| {
                            o.end == StaircaseEnd::Fell && o.fall_state == Some(ModeState::SafeStop)
                        })
                        .count(),
                    stops: count(StaircaseEnd::Stopped),
                    time_limits: count(StaircaseEnd::TimeLimit),
                    median_ascent_s: median(up),
                    median_descent_s: median(down),
                }
            })
            .collect()
    }

    /// The table, one row per riser, as Markdown.
    pub fn to_markdown(&self, tread_m: f32) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| riser m (tread {tread_m:.2} m) | runs | exits | ascents | descents | falls (up / landing / down / other) | falls per flight | falls after a safe stop | stops | time limit | median s up / down |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
        let secs = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.1}"));
        for r in self.rows() {
            let f = r.falls_by_phase;
            let _ = writeln!(
                out,
                "| {:.2} | {} | {} | {} | {} | {} ({} / {} / {} / {}) | {:.1} % | {} | {} | {} | {} / {} |",
                r.riser_m,
                r.runs,
                r.exits,
                r.ascents,
                r.descents,
                r.falls(),
                f[1],
                f[2],
                f[3],
                f[0] + f[4],
                r.fall_percent(),
                r.falls_after_stop,
                r.stops,
                r.time_limits,
                secs(r.median_ascent_s),
                secs(r.median_descent_s),
            );
        }
        let _ = writeln!(
            out,
            "\nWhat raised the stops (the fail-safe's first stop of each run that fell after one or ended stopped):\n"
        );
        for (&riser_m, runs) in self.risers_m.iter().zip(&self.runs) {
            let reasons = |fell: bool| {
                name_counts(&count_by_name(runs.iter().filter_map(|s| {
                    let o = s.staircase?;
                    let stop = s.first_stop?;
                    let counted = if fell {
                        o.end == StaircaseEnd::Fell
                            && s.fall.is_some_and(|f| stop.time_s <= f.time_s)
                    } else {
                        o.end == StaircaseEnd::Stopped
                    };
                    counted.then(|| stop.reason_name())
                })))
            };
            let _ = writeln!(
                out,
                "- {riser_m:.2} m: falls after a stop {}; stops {}",
                reasons(true),
                reasons(false)
            );
        }
        out
    }

    /// One line per run: riser, seed, end, where, flight times, passenger, fall state.
    pub fn to_csv(&self) -> String {
        let records = self
            .risers_m
            .iter()
            .zip(&self.runs)
            .flat_map(|(&riser_m, runs)| {
                runs.iter().filter_map(move |s| {
                    let o = s.staircase?;
                    let r2 = |t: Option<f64>| t.map(|t| rounded(t, 2));
                    Some(StaircaseRecord {
                        riser_m,
                        tread_m: o.tread_m,
                        seed: s.seed,
                        end: o.end.name(),
                        end_phase: o.end_phase.name(o.riser_m >= 0.0),
                        first_flight_s: r2(o.first_flight_s),
                        second_flight_s: r2(o.second_flight_s),
                        passenger_kg: rounded(f64::from(s.passenger_kg), 1),
                        fall_time_s: r2(s.fall.map(|f| f.time_s)),
                        fall_driven_by: o.fall_state.map_or("", crate::report::state_name),
                        safe_stop_ticks: s.action_ticks[3],
                        stop_time_s: r2(s.first_stop.map(|t| t.time_s)),
                        stop_reason: s.first_stop.map_or(String::new(), |t| t.reason_name()),
                    })
                })
            });
        csv_of(records)
    }
}
