//! Writing a run's results: `config.yaml`, `generations.csv`,
//! `populations/`, `figures/`, `report.md`; and reading a run back.

use crate::plot::PlotError;
use kilobot_evolve::{EvolveError, ExperimentConfig, LoadError, TrialResult, generations_csv};
use std::io;
use std::path::{Path, PathBuf};

/// Why a run's results could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("writing {}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("populations: {0}")]
    Json(#[from] serde_json::Error),
    #[error("figures: {0}")]
    Plot(#[from] PlotError),
    #[error("snapshots: {0}")]
    Snapshot(#[from] EvolveError),
    #[error(transparent)]
    Folder(#[from] crate::checkpoint::FolderError),
}

/// Why a run folder could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{0}: the folder name is not UTF-8")]
    NotUtf8(PathBuf),
    #[error(transparent)]
    Config(#[from] LoadError),
    #[error("cannot read {}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: {source}", path.display())]
    Json { path: PathBuf, source: serde_json::Error },
    #[error("{} holds no trial results", .0.display())]
    Empty(PathBuf),
    #[error("{}, line {line}: {source}", path.display())]
    Csv { path: PathBuf, line: usize, source: kilobot_evolve::CsvError },
    #[error("{}: neither generations.csv nor generations.csv.zst is there", .0.display())]
    NoGenerations(PathBuf),
}

fn write(path: PathBuf, contents: impl AsRef<[u8]>) -> Result<(), WriteError> {
    std::fs::write(&path, contents).map_err(|source| WriteError::Io { path, source })
}

/// Writes config.yaml, generations.csv, populations/*.json, figures/ and report.md into `dir`.
pub fn write_all(dir: &Path, cfg: &ExperimentConfig, results: &[TrialResult]) -> Result<(), WriteError> {
    let pops = dir.join("populations");
    std::fs::create_dir_all(&pops).map_err(|source| WriteError::Io { path: pops.clone(), source })?;
    let yaml = format!(
        "# Resolved config of this run (config hash {}); re-run with\n#   kilobots evolve {}\n{}",
        cfg.config_hash(),
        dir.join("config.yaml").display(),
        cfg.to_yaml()
    );
    write(dir.join("config.yaml"), yaml)?;
    // Atomically: it replaces the rows a run appended as it went.
    crate::checkpoint::write_atomically(&dir.join("generations.csv"), generations_csv(results).as_bytes())?;
    for r in results {
        let json = serde_json::to_string_pretty(r)?;
        write(pops.join(format!("{}_trial{:02}.json", r.setting, r.trial)), json)?;
    }
    draw_figures(dir, cfg, results)?;
    write(dir.join("report.md"), crate::report::experiment_report(cfg, results, "figures"))
}

/// The run folder's `config.yaml`.
fn read_config(dir: &Path) -> Result<ExperimentConfig, ReadError> {
    let config = dir.join("config.yaml");
    Ok(ExperimentConfig::load(config.to_str().ok_or_else(|| ReadError::NotUtf8(dir.to_path_buf()))?)?)
}

/// A reading error at `path`, for `map_err`.
fn unreadable(path: &Path) -> impl FnOnce(io::Error) -> ReadError + use<> {
    let path = path.to_path_buf();
    move |source| ReadError::Io { path, source }
}

/// Reads a run back from its folder: `config.yaml` and `populations/*.json`
/// or `*.json.zst` (which hold every generation's record), in (setting,
/// trial) order.
pub fn read_run(dir: &Path) -> Result<(ExperimentConfig, Vec<TrialResult>), ReadError> {
    let cfg = read_config(dir)?;
    let pops = dir.join("populations");
    let mut results = Vec::new();
    for entry in std::fs::read_dir(&pops).map_err(unreadable(&pops))? {
        let path = entry.map_err(unreadable(&pops))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let bytes = if name.ends_with(".json") {
            std::fs::read(&path).map_err(unreadable(&path))?
        } else if name.ends_with(".json.zst") {
            // A study commits its populations compressed.
            zstd::decode_all(std::fs::File::open(&path).map_err(unreadable(&path))?).map_err(unreadable(&path))?
        } else {
            continue;
        };
        let r: TrialResult =
            serde_json::from_slice(&bytes).map_err(|source| ReadError::Json { path: path.clone(), source })?;
        results.push(r);
    }
    if results.is_empty() {
        return Err(ReadError::Empty(pops));
    }
    let rank = |r: &TrialResult| cfg.settings.iter().position(|s| *s == r.setting).unwrap_or(usize::MAX);
    results.sort_by(|a, b| {
        rank(a).cmp(&rank(b)).then(a.setting.to_string().cmp(&b.setting.to_string())).then(a.trial.cmp(&b.trial))
    });
    Ok((cfg, results))
}

/// Reads a run's curves back from its folder: `config.yaml` and
/// `generations.csv`, or `generations.csv.zst` (as a study commits a large
/// one), one [`TrialResult`] per (setting, trial) in the file's order,
/// without final populations. What needs only the generations (the
/// sensitivity tables) reads a run this way.
pub fn read_generations(dir: &Path) -> Result<(ExperimentConfig, Vec<TrialResult>), ReadError> {
    let cfg = read_config(dir)?;
    let (plain, packed) = (dir.join("generations.csv"), dir.join("generations.csv.zst"));
    let (path, text) = if plain.exists() {
        (plain.clone(), std::fs::read_to_string(&plain).map_err(unreadable(&plain))?)
    } else if packed.exists() {
        let file = std::fs::File::open(&packed).map_err(unreadable(&packed))?;
        let bytes = zstd::decode_all(file).map_err(unreadable(&packed))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| unreadable(&packed)(io::Error::new(io::ErrorKind::InvalidData, e.utf8_error())))?;
        (packed, text)
    } else {
        return Err(ReadError::NoGenerations(dir.to_path_buf()));
    };
    let mut results: Vec<TrialResult> = Vec::new();
    for (i, row) in text.lines().enumerate().skip(1).filter(|(_, row)| !row.is_empty()) {
        let g = kilobot_evolve::GenerationRecord::from_csv_line(row).map_err(|source| ReadError::Csv {
            path: path.clone(),
            line: i + 1,
            source,
        })?;
        match results.last_mut() {
            Some(r) if r.setting == g.setting && r.trial == g.trial => r.generations.push(g),
            _ => results.push(TrialResult {
                setting: g.setting,
                trial: g.trial,
                trial_seed: kilobot_evolve::trial_seed(cfg.seed, g.trial),
                generations: vec![g],
                final_population: Vec::new(),
                history: Vec::new(),
                snapshots: None,
            }),
        }
    }
    if results.is_empty() {
        return Err(ReadError::Empty(path));
    }
    Ok((cfg, results))
}

/// Draws every figure of a run into `dir/figures`: the per-generation
/// curves, and per setting the arena snapshots of trial 0's final generation.
pub fn draw_figures(dir: &Path, cfg: &ExperimentConfig, results: &[TrialResult]) -> Result<(), WriteError> {
    let figures = dir.join("figures");
    crate::plot::draw_curves(&figures, &cfg.name, results)?;
    for r in results.iter().filter(|r| r.trial == 0) {
        let frames = crate::snapshot::final_generation_frames(cfg, r)?;
        crate::plot::draw_snapshots(
            &figures,
            &cfg.name,
            r.setting,
            &frames,
            cfg.sim.arena.size_m,
            cfg.sim.robots.radius_m,
        )?;
    }
    Ok(())
}
