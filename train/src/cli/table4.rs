//! `train table4`: the paper's Table 4 over the shipped (or given) policies.

use std::path::PathBuf;

use sim_core::robot::RobotModel;

use crate::TrainError;

/// `train table4`'s options.
#[derive(clap::Args, Debug)]
pub struct Table4Args {
    /// Episodes per policy and mode.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed.
    #[arg(long, default_value_t = 1000)]
    pub seed: u64,
    /// Walking teacher (default: fixtures/policy/walking.postcard).
    #[arg(long)]
    pub walking: Option<PathBuf>,
    /// Wheeled teacher (default: fixtures/policy/wheeled.postcard).
    #[arg(long)]
    pub wheeled: Option<PathBuf>,
    /// Student (default: fixtures/policy/student.postcard).
    #[arg(long)]
    pub student: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "runs/table4")]
    pub out: PathBuf,
}

/// `train table4`: the table, its JSON and its report.
pub fn cmd_table4(model: &RobotModel, a: Table4Args) -> Result<(), TrainError> {
    run_table4(
        model,
        [a.walking, a.wheeled, a.student],
        a.episodes.max(1),
        a.seed,
        &a.out,
    )
}

/// `train table4`: the three policies (`None`: the shipped one) on the same seeds, and the report.
fn run_table4(
    model: &RobotModel,
    paths: [Option<PathBuf>; 3],
    episodes: usize,
    seed: u64,
    out: &std::path::Path,
) -> Result<(), TrainError> {
    let names = ["walking.postcard", "wheeled.postcard", "student.postcard"];
    let paths: Vec<PathBuf> = paths
        .into_iter()
        .zip(names)
        .map(|(p, name)| p.unwrap_or_else(|| sim_core::policy_io::fixture_policy(name)))
        .collect();
    let loaded = paths
        .iter()
        .map(|p| crate::table4::LoadedPolicy::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    let started = std::time::Instant::now();
    let rows = crate::table4::table4(model, &loaded[0], &loaded[1], &loaded[2], episodes, seed);
    let table = crate::table4::markdown(&rows);
    let io = TrainError::io;
    std::fs::create_dir_all(out).map_err(io(out))?;
    std::fs::write(out.join("table4.md"), &table).map_err(io(out))?;
    std::fs::write(
        out.join("table4.json"),
        serde_json::to_string_pretty(&rows).expect("serialisable"),
    )
    .map_err(io(out))?;
    let report = format!(
        "# The paper's Table 4\n\nEach mode's teacher (individual) and the student in that mode \
         (distilled), {episodes} episodes each on the same environments (seed {seed}; all ten levels, \
         noise, passenger randomisation and disturbances on). Rewards are episode sums with this \
         repository's reward terms, which follow the reference's (`docs/design.md`); the paper's \
         figures are for its robot and simulator.\n\nPolicies: {}, {}, {}.\n\n{table}\n\
         Data: `table4.json` (the full evaluations).\n",
        sim_core::policy_io::shown_path(&paths[0]),
        sim_core::policy_io::shown_path(&paths[1]),
        sim_core::policy_io::shown_path(&paths[2]),
    );
    std::fs::write(out.join("report.md"), report).map_err(io(out))?;
    print!("{table}");
    println!(
        "wall time {:.1} s; run folder {} (report.md)",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}
