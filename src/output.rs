//! Writing a run's results: `config.yaml`, `generations.csv`,
//! `populations/`, `figures/`.

use crate::evolve::{CSV_HEADER, TrialResult};
use crate::experiment::ExperimentConfig;
use std::fmt::Write as _;
use std::io;
use std::path::Path;

/// FNV-1a of the resolved config's YAML: a short fingerprint written next to results.
pub fn config_hash(cfg: &ExperimentConfig) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in cfg.to_yaml().bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// `generations.csv`: a header, then one line per setting, trial and generation.
pub fn generations_csv(results: &[TrialResult]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in results {
        for g in &r.generations {
            let _ = writeln!(out, "{}", g.csv_line());
        }
    }
    out
}

/// Writes config.yaml, generations.csv, populations/*.json and figures/*.svg into `dir`.
pub fn write_all(dir: &Path, cfg: &ExperimentConfig, results: &[TrialResult]) -> io::Result<()> {
    std::fs::create_dir_all(dir.join("populations"))?;
    let yaml = format!(
        "# Resolved config of this run (config hash {}); re-run with\n#   kilobots evolve {}\n{}",
        config_hash(cfg),
        dir.join("config.yaml").display(),
        cfg.to_yaml()
    );
    std::fs::write(dir.join("config.yaml"), yaml)?;
    std::fs::write(dir.join("generations.csv"), generations_csv(results))?;
    for r in results {
        let path = dir
            .join("populations")
            .join(format!("{}_trial{:02}.json", r.setting, r.trial));
        let json = serde_json::to_string_pretty(r).map_err(io::Error::other)?;
        std::fs::write(path, json)?;
    }
    crate::plot::draw_all(&dir.join("figures"), results).map_err(io::Error::other)?;
    Ok(())
}
