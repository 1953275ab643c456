//! `sim comfort`: the ride-comfort protocol with the shipped student (or `--policy`, or the walking
//! expert), every condition or the named ones, over one or more seeds.

use std::path::PathBuf;

use rayon::prelude::*;
use sim::comfort::{PROTOCOL, Ride, RideFigures, RideOptions, ride};
use sim::scenario::Driver;
use sim_core::SimError;
use sim_core::robot::RobotModel;

use super::conditions::PolicyArgs;
use super::progress_bar;

/// `sim comfort`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct ComfortArgs {
    /// Conditions to ride, comma-separated (default: all; `sim comfort --list` names them).
    #[arg(long, value_delimiter = ',')]
    conditions: Vec<String>,
    /// List the conditions and exit.
    #[arg(long)]
    list: bool,
    /// Seeds `A..B` (inclusive); each condition is ridden once per seed.
    #[arg(long, default_value = "1..1")]
    seeds: String,
    /// Length of a steady ride's record, s.
    #[arg(long, default_value_t = sim::comfort::ride::STEADY_RECORD_S)]
    record_s: f64,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Drive with the privileged walking expert instead of the controller (the walking conditions
    /// only: the student's teacher, to compare the clone with what it was cloned from).
    #[arg(long)]
    expert: bool,
    /// Run folder (default: runs/comfort).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Rides the protocol and writes its report.
pub fn run(model: &RobotModel, args: &ComfortArgs) -> Result<(), SimError> {
    if args.list {
        for c in &PROTOCOL {
            println!(
                "{:22} {:?} on {} at {} m/s, {:?}",
                c.name,
                c.mode,
                c.ground.name(),
                c.speed_m_s,
                c.manoeuvre
            );
        }
        return Ok(());
    }
    let conditions: Vec<_> = if args.conditions.is_empty() {
        PROTOCOL
            .iter()
            .filter(|c| !args.expert || c.expert_can_ride())
            .collect()
    } else {
        args.conditions
            .iter()
            .map(|n| {
                sim::comfort::protocol::named(n).ok_or_else(|| {
                    SimError::Config(format!("unknown condition '{n}' (sim comfort --list)"))
                })
            })
            .collect::<Result<_, _>>()?
    };
    if let Some(c) = conditions
        .iter()
        .find(|c| args.expert && !c.expert_can_ride())
    {
        return Err(SimError::Config(format!(
            "the walking expert cannot ride '{}' (it walks and does not transform)",
            c.name
        )));
    }
    if args.record_s.is_nan() || args.record_s <= 0.0 {
        return Err(SimError::Config("--record-s must be positive".into()));
    }
    let seeds = sim::course::batch::parse_seeds(&args.seeds).map_err(SimError::Config)?;
    let policy = args.policy.load()?;
    let (driver, driven_by) = if args.expert {
        (
            Driver::WalkingExpert,
            "the walking expert (privileged)".to_string(),
        )
    } else {
        (
            Driver::Controller,
            format!("the controller with `{}`", policy.path.display()),
        )
    };
    let jobs: Vec<(usize, u64)> = (0..conditions.len())
        .flat_map(|i| seeds.clone().map(move |s| (i, s)))
        .collect();
    let bar = progress_bar(
        jobs.len() as u64,
        "comfort [{bar:40}] {pos}/{len} rides ({elapsed})",
    );
    let started = std::time::Instant::now();
    let first_seed = *seeds.start();
    let rides: Vec<(RideFigures, Option<Ride>)> = jobs
        .par_iter()
        .map(|&(i, seed)| {
            let options = RideOptions {
                seed,
                record_s: args.record_s,
                driver,
                ..RideOptions::default()
            };
            let r = ride(model, &policy.data, conditions[i], &options);
            bar.inc(1);
            let figures = RideFigures::of(&r);
            (figures, (seed == first_seed).then_some(r))
        })
        .collect();
    bar.finish_and_clear();
    let (figures, plotted): (Vec<RideFigures>, Vec<Option<Ride>>) = rides.into_iter().unzip();
    let plotted: Vec<Ride> = plotted.into_iter().flatten().collect();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/comfort"));
    sim::comfort::report::write_report(&out, &figures, &plotted, &driven_by)?;
    print!("{}", sim::comfort::report::markdown_table(&figures));
    println!();
    print!("{}", sim::comfort::report::targets_table(&figures));
    println!(
        "wall time {:.1} s; run folder {} (report.md)",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}
