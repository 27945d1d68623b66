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
        let path = dir.join("populations").join(format!("{}_trial{:02}.json", r.setting, r.trial));
        let json = serde_json::to_string_pretty(r).map_err(io::Error::other)?;
        std::fs::write(path, json)?;
    }
    draw_figures(dir, cfg, results)?;
    std::fs::write(dir.join("report.md"), crate::report::experiment_report(cfg, results, "figures"))
}

/// Reads a run back from its folder: `config.yaml` and `populations/*.json`
/// (which hold every generation's record), in (setting, trial) order.
pub fn read_run(dir: &Path) -> Result<(ExperimentConfig, Vec<TrialResult>), String> {
    let config = dir.join("config.yaml");
    let cfg = ExperimentConfig::load(config.to_str().ok_or("folder name is not UTF-8")?).map_err(|e| e.to_string())?;
    let pops = dir.join("populations");
    let mut results = Vec::new();
    let entries = std::fs::read_dir(&pops).map_err(|e| format!("cannot read {}: {e}", pops.display()))?;
    for entry in entries {
        let path = entry.map_err(|e| e.to_string())?.path();
        if path.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let r: TrialResult = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            results.push(r);
        }
    }
    if results.is_empty() {
        return Err(format!("{} holds no trial results", pops.display()));
    }
    let order: Vec<String> = cfg.parsed_settings().iter().map(|s| s.to_string()).collect();
    let rank = |s: &str| order.iter().position(|o| o == s).unwrap_or(usize::MAX);
    results.sort_by(|a, b| {
        rank(&a.setting).cmp(&rank(&b.setting)).then(a.setting.cmp(&b.setting)).then(a.trial.cmp(&b.trial))
    });
    Ok((cfg, results))
}

/// Draws every figure of a run into `dir/figures`: the per-generation
/// curves, and per setting the arena snapshots of trial 0's final generation.
pub fn draw_figures(dir: &Path, cfg: &ExperimentConfig, results: &[TrialResult]) -> io::Result<()> {
    let figures = dir.join("figures");
    crate::plot::draw_curves(&figures, &cfg.name, results).map_err(io::Error::other)?;
    for r in results.iter().filter(|r| r.trial == 0) {
        let frames = crate::snapshot::final_generation_frames(cfg, r).map_err(io::Error::other)?;
        crate::plot::draw_snapshots(
            &figures,
            &cfg.name,
            &r.setting,
            &frames,
            cfg.sim.arena.size_m,
            cfg.sim.robots.radius_m,
        )
        .map_err(io::Error::other)?;
    }
    Ok(())
}
