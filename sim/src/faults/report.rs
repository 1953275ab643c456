//! A fault campaign's tables: per fault kind and activity the detection latency, the fail-safe's
//! action against the table's, the time to standstill and the falls; the pushes' falls against
//! their impulse; the targets; the per-trial CSV.

use std::fmt::Write as _;

use controller::failsafe::{Action, Condition};
use controller::layout::LocomotionMode;

use super::campaign::FaultCampaign;
use super::trial::{Activity, FaultKind, TrialOutcome};
use crate::table::{csv_of, rounded};

/// The push impulse bins of the push table, N s (lower edges; the last bin is open).
pub const PUSH_IMPULSE_BINS_N_S: [f32; 5] = [20.0, 40.0, 60.0, 80.0, 100.0];

/// Share of trials of each fault kind but the push that must end without a fall.
pub const NO_FALL_TARGET: f64 = 0.99;

/// The figures of one fault kind in one activity.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CellSummary {
    /// The fault.
    pub kind: FaultKind,
    /// The activity.
    pub activity: Activity,
    /// Trials run.
    pub trials: usize,
    /// Trials whose fault struck while the controller was transforming.
    pub during_transformation: usize,
    /// Trials whose fault was reported by its expected condition (for the faults without one: that
    /// drew any action).
    pub detected: usize,
    /// Detection latency over the detected trials, ticks: median and maximum.
    pub latency_ticks: Option<(u32, u32)>,
    /// Detected trials where the fail-safe did what its table says (faults with an expectation).
    pub as_expected: Option<usize>,
    /// Detected trials that could be judged: all but those detected so late in the observation
    /// that the table's escalation was not yet due when it ended.
    pub judged: usize,
    /// Trials that ended in a latched stop.
    pub stopped: usize,
    /// Time from the stop to standstill over the trials that stopped and came to rest, s: median
    /// and maximum.
    pub standstill_s: Option<(f64, f64)>,
    /// Trials that ended in a fall.
    pub falls: usize,
    /// While transforming: trials that ended in the requested mode, the transformation finished.
    pub transformed: Option<usize>,
}

impl FaultCampaign {
    /// The trials of `kind` in `activity`.
    pub fn cell(&self, kind: FaultKind, activity: Activity) -> impl Iterator<Item = &TrialOutcome> {
        self.trials
            .iter()
            .filter(move |t| t.kind == kind && t.activity == activity)
    }

    /// One summary per fault kind and activity, in table order.
    pub fn summaries(&self) -> Vec<CellSummary> {
        self.kinds
            .iter()
            .flat_map(|&kind| Activity::ALL.iter().map(move |&a| (kind, a)))
            .map(|(kind, activity)| {
                let cell: Vec<&TrialOutcome> = self.cell(kind, activity).collect();
                let mut latency: Vec<u32> =
                    cell.iter().filter_map(|t| t.detected_after_ticks).collect();
                latency.sort_unstable();
                let mut standstill: Vec<f64> =
                    cell.iter().filter_map(|t| t.standstill_after_s).collect();
                standstill.sort_by(f64::total_cmp);
                CellSummary {
                    kind,
                    activity,
                    trials: cell.len(),
                    during_transformation: cell.iter().filter(|t| t.during_transformation).count(),
                    detected: latency.len(),
                    latency_ticks: median_max(&latency),
                    as_expected: kind.expected(activity).map(|_| {
                        cell.iter()
                            .filter(|t| t.action_as_expected == Some(true))
                            .count()
                    }),
                    judged: cell
                        .iter()
                        .filter(|t| t.action_as_expected.is_some())
                        .count(),
                    stopped: cell.iter().filter(|t| t.latched.is_some()).count(),
                    standstill_s: median_max(&standstill),
                    falls: cell.iter().filter(|t| t.fall.is_some()).count(),
                    transformed: (activity == Activity::Transforming)
                        .then(|| cell.iter().filter(|t| t.transformed == Some(true)).count()),
                }
            })
            .collect()
    }

    /// Per activity and push impulse bin: falls and trials.
    pub fn push_falls_by_impulse(&self) -> Vec<(Activity, [(usize, usize); 5])> {
        Activity::ALL
            .iter()
            .map(|&a| {
                let mut bins = [(0, 0); 5];
                for t in self.cell(FaultKind::Push, a) {
                    let impulse = t.push_impulse_n_s.unwrap_or(0.0);
                    let bin = PUSH_IMPULSE_BINS_N_S
                        .iter()
                        .rposition(|&lo| impulse >= lo)
                        .unwrap_or(0);
                    bins[bin].1 += 1;
                    if t.fall.is_some() {
                        bins[bin].0 += 1;
                    }
                }
                (a, bins)
            })
            .collect()
    }

    /// The campaign's tables and targets in Markdown.
    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(
            md,
            "Fault injection, {} trials per fault and activity, seed {}.\n",
            self.trials_per_cell, self.seed
        );
        md.push_str(
            "| fault | activity | expected | detected | latency ticks (median / max) | action as expected | stopped | standstill s (median / max) | falls | transformed |\n",
        );
        md.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for c in self.summaries() {
            let expected =
                c.kind
                    .expected(c.activity)
                    .map_or("no stop (none or a warning)".into(), |e| {
                        let mut s = format!("{:?}", e.condition);
                        if let Some(alt) = e.alternative {
                            let _ = write!(s, " or {alt:?}");
                        }
                        let _ = write!(s, ": {:?}", e.first_action);
                        if let Some(then) = e.escalates_to {
                            let _ = write!(s, ", then {then:?}");
                        }
                        s
                    });
            let activity = if c.activity == Activity::Transforming {
                format!("transforming ({} during)", c.during_transformation)
            } else {
                c.activity.name().into()
            };
            let _ = writeln!(
                md,
                "| {} | {activity} | {expected} | {} | {} | {} | {} | {} | {} | {} |",
                c.kind.name(),
                c.detected,
                c.latency_ticks
                    .map_or("-".into(), |(m, x)| format!("{m} / {x}")),
                c.as_expected
                    .map_or("-".into(), |n| format!("{n} of {}", c.judged)),
                c.stopped,
                c.standstill_s
                    .map_or("-".into(), |(m, x)| format!("{m:.2} / {x:.2}")),
                c.falls,
                c.transformed.map_or("-".into(), |n| n.to_string()),
            );
        }
        md.push_str("\nPushes: falls / trials by impulse (force x duration)\n\n| activity |");
        for (i, lo) in PUSH_IMPULSE_BINS_N_S.iter().enumerate() {
            match PUSH_IMPULSE_BINS_N_S.get(i + 1) {
                Some(hi) => {
                    let _ = write!(md, " {lo:.0}-{hi:.0} N s |");
                }
                None => {
                    let _ = write!(md, " {lo:.0}+ N s |");
                }
            }
        }
        md.push_str("\n|---|---|---|---|---|---|\n");
        for (a, bins) in self.push_falls_by_impulse() {
            let _ = write!(md, "| {} |", a.name());
            for (falls, n) in bins {
                let _ = write!(md, " {falls} / {n} |");
            }
            md.push('\n');
        }
        md.push('\n');
        md.push_str(&self.targets());
        md
    }

    /// The targets, each with whether it is met.
    pub fn targets(&self) -> String {
        let mut out = String::new();
        let (mut ok, mut judged, mut late) = (0, 0, 0);
        for c in self.summaries() {
            if let Some(n) = c.as_expected {
                ok += n;
                judged += c.judged;
                late += c.detected - c.judged;
            }
        }
        let _ = writeln!(
            out,
            "- expected action within 1 tick of detection: {ok} of {judged} detected trials ({}; \
             {late} more detected too late in the observation to see the escalation)",
            if ok == judged { "met" } else { "NOT met" }
        );
        for &kind in &self.kinds {
            if kind == FaultKind::Push {
                continue;
            }
            let trials: Vec<&TrialOutcome> =
                self.trials.iter().filter(|t| t.kind == kind).collect();
            let falls = trials.iter().filter(|t| t.fall.is_some()).count();
            let upright = 1.0 - falls as f64 / trials.len().max(1) as f64;
            let _ = writeln!(
                out,
                "- {}: no fall in {:.1} % of {} trials ({})",
                kind.name(),
                100.0 * upright,
                trials.len(),
                if upright >= NO_FALL_TARGET {
                    "met"
                } else {
                    "NOT met"
                }
            );
        }
        let undetected: usize = self
            .summaries()
            .iter()
            .filter(|c| c.kind.expected(c.activity).is_some())
            .map(|c| c.trials - c.detected)
            .sum();
        let _ = writeln!(
            out,
            "- faults with an expected condition that it never reported: {undetected} trials (see faults.csv)"
        );
        out
    }

    /// One CSV row per trial.
    pub fn to_csv(&self) -> String {
        csv_of(self.trials.iter().map(TrialRecord::of))
    }

    /// One CSV row per fault kind and activity.
    pub fn summary_csv(&self) -> String {
        csv_of(self.summaries().iter().map(SummaryRecord::of))
    }
}

/// A trial as a row of `faults.csv`.
#[derive(serde::Serialize)]
struct TrialRecord {
    kind: &'static str,
    activity: &'static str,
    trial: u32,
    seed: u64,
    passenger_kg: f64,
    start_mode: LocomotionMode,
    fault_tick: u32,
    during_transformation: bool,
    magnitude: f64,
    push_impulse_n_s: Option<f64>,
    detected_after_ticks: Option<u32>,
    first_reason: Option<Condition>,
    first_action: Option<Action>,
    action_as_expected: Option<bool>,
    peak_action: Action,
    latched: Option<Action>,
    standstill_after_s: Option<f64>,
    joint_error_max_rad: Option<f64>,
    fall: &'static str,
    transformed: Option<bool>,
}

impl TrialRecord {
    fn of(t: &TrialOutcome) -> Self {
        Self {
            kind: t.kind.name(),
            activity: t.activity.name(),
            trial: t.trial,
            seed: t.seed,
            passenger_kg: rounded(f64::from(t.passenger_kg), 1),
            start_mode: t.start_mode,
            fault_tick: t.fault_tick,
            during_transformation: t.during_transformation,
            magnitude: rounded(f64::from(t.magnitude), 3),
            push_impulse_n_s: t.push_impulse_n_s.map(|p| rounded(f64::from(p), 1)),
            detected_after_ticks: t.detected_after_ticks,
            first_reason: t.first_reaction.map(|(c, _)| c),
            first_action: t.first_reaction.map(|(_, a)| a),
            action_as_expected: t.action_as_expected,
            peak_action: t.peak_action,
            latched: t.latched,
            standstill_after_s: t.standstill_after_s.map(|s| rounded(s, 2)),
            joint_error_max_rad: t.joint_error_max_rad.map(|e| rounded(f64::from(e), 3)),
            fall: t.fall.map_or("", |c| c.name()),
            transformed: t.transformed,
        }
    }
}

/// A fault kind and activity as a row of `faults_summary.csv`.
#[derive(serde::Serialize)]
struct SummaryRecord {
    kind: &'static str,
    activity: &'static str,
    trials: usize,
    during_transformation: usize,
    detected: usize,
    latency_median_ticks: Option<u32>,
    latency_max_ticks: Option<u32>,
    as_expected: Option<usize>,
    stopped: usize,
    standstill_median_s: Option<f64>,
    standstill_max_s: Option<f64>,
    falls: usize,
    transformed: Option<usize>,
}

impl SummaryRecord {
    fn of(c: &CellSummary) -> Self {
        Self {
            kind: c.kind.name(),
            activity: c.activity.name(),
            trials: c.trials,
            during_transformation: c.during_transformation,
            detected: c.detected,
            latency_median_ticks: c.latency_ticks.map(|(m, _)| m),
            latency_max_ticks: c.latency_ticks.map(|(_, x)| x),
            as_expected: c.as_expected,
            stopped: c.stopped,
            standstill_median_s: c.standstill_s.map(|(m, _)| rounded(m, 2)),
            standstill_max_s: c.standstill_s.map(|(_, x)| rounded(x, 2)),
            falls: c.falls,
            transformed: c.transformed,
        }
    }
}

/// The median (upper of the two middle values) and the maximum of sorted `v`.
fn median_max<T: Copy>(v: &[T]) -> Option<(T, T)> {
    Some((*v.get(v.len() / 2)?, *v.last()?))
}
