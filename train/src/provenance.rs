//! Provenance of a shipped policy: what produced it and how it measures, as one JSON file beside it.

use std::path::Path;

use crate::TrainError;

/// Everything a reader needs to trust and reproduce a policy file.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Provenance {
    /// The policy file this describes.
    pub policy: String,
    /// The command that reproduces it.
    pub command: String,
    /// The run folder it came from.
    pub run: String,
    /// The source revision (`git rev-parse HEAD`), if available.
    pub revision: Option<String>,
    /// The run's config file (TOML), if present.
    pub config_toml: Option<String>,
    /// Iterations (PPO) or epochs (distillation) in the run's log.
    pub iterations: u64,
    /// Environment samples the run consumed.
    pub samples: u64,
    /// Training wall time, s (sum of the logged rollout and update times).
    pub wall_time_s: f64,
    /// The last logged row, column by column.
    pub final_log: serde_json::Map<String, serde_json::Value>,
    /// Evaluation reports (`train eval` JSON), as given.
    pub evaluations: Vec<serde_json::Value>,
}

fn last_log_row(csv: &str) -> serde_json::Map<String, serde_json::Value> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let last = lines
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or_default();
    header
        .iter()
        .zip(last.split(','))
        .map(|(k, v)| {
            let value = v
                .parse::<f64>()
                .ok()
                .and_then(serde_json::Number::from_f64)
                .map_or_else(
                    || serde_json::Value::String(v.to_owned()),
                    serde_json::Value::Number,
                );
            ((*k).to_owned(), value)
        })
        .collect()
}

fn column_sum(csv: &str, names: &[&str]) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .filter_map(|n| header.iter().position(|h| h == n))
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            idx.iter()
                .filter_map(|&i| cells.get(i).and_then(|c| c.parse::<f64>().ok()))
                .sum::<f64>()
        })
        .sum()
}

/// Builds the provenance of `policy` from its run folder (`log.csv`, `distill_log.csv` or
/// `warm_start_log.csv`, and `config.toml`) and evaluation JSON files.
pub fn collect(
    policy: &Path,
    run: &Path,
    command: &str,
    evaluations: &[std::path::PathBuf],
) -> Result<Provenance, TrainError> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(TrainError::io(p));
    let log = read(&run.join("log.csv"))
        .or_else(|_| read(&run.join("distill_log.csv")))
        .or_else(|_| read(&run.join("warm_start_log.csv")))?;
    let final_log = last_log_row(&log);
    let number = |k: &str| final_log.get(k).and_then(serde_json::Value::as_f64);
    let iterations = number("iteration")
        .or_else(|| number("epoch"))
        .unwrap_or(0.0) as u64;
    let samples = number("samples").unwrap_or(0.0) as u64;
    let evaluations = evaluations
        .iter()
        .map(|p| {
            read(p).and_then(|t| serde_json::from_str(&t).map_err(|e| TrainError::malformed(p, e)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let revision = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    Ok(Provenance {
        policy: policy.display().to_string(),
        command: command.to_owned(),
        run: run.display().to_string(),
        revision,
        config_toml: read(&run.join("config.toml")).ok(),
        iterations,
        samples,
        wall_time_s: column_sum(&log, &["rollout_s", "update_s"]),
        final_log,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_last_row_and_sums_the_times() {
        let csv = "iteration,samples,rollout_s,update_s,note\n1,10,0.5,0.25,a\n2,20,1.0,0.25,b\n";
        let row = last_log_row(csv);
        assert_eq!(row["iteration"], 2.0);
        assert_eq!(row["note"], "b");
        assert!((column_sum(csv, &["rollout_s", "update_s"]) - 2.0).abs() < 1e-12);
    }
}
