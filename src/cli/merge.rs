//! `kilobots merge`: the folders of a run's slices (`evolve --trial-slice`)
//! joined into the folder the whole run writes. Every part must hold the
//! same config, and the parts together every trial once, complete; then
//! their checkpoints go into OUT and the run is finished from them as
//! `--resume` finishes one, which writes the whole run's bytes: results,
//! figures and the bag.

use super::evolve::{Recording, Transport, run_and_write};
use kilobot_bag::RecordMode;
use kilobot_evolve::exit::{BadArgument, Failure, StopSignals};
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_report::checkpoint::{OpenMode, RunFolder, TrialCheckpoint, trial_checkpoints};
use kilobot_report::progress::summary;
use kilobot_ros::record::BagWriter;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The folder to write the whole run into.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// The slices' run folders (or any run folders of the same config
    /// that hold different trials).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// What goes into OUT/bag, as `kilobots evolve --record`.
    #[arg(long, default_value = "final")]
    pub record: RecordMode,
    /// Threads for the bag's evaluations (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// No progress output.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// The parts' config and every trial's checkpoint, checked: one config,
/// each trial of it once and complete.
fn gather(parts: &[PathBuf]) -> Result<(ExperimentConfig, Vec<TrialCheckpoint>), Failure> {
    let bad = |why: String| Failure::usage(BadArgument::new("PART", why));
    let mut cfg: Option<(ExperimentConfig, &PathBuf)> = None;
    let mut held: BTreeMap<(String, usize), (TrialCheckpoint, &PathBuf)> = BTreeMap::new();
    for part in parts {
        if !part.join("checkpoints").join("run.yaml").exists() {
            return Err(bad(format!("{} is not a run folder (it holds no checkpoints/run.yaml)", part.display())));
        }
        let found = RunFolder::resumed_config(part).map_err(|e| bad(format!("{}: {e}", part.display())))?;
        match &cfg {
            Some((first, first_part)) if first.config_hash() != found.config_hash() => {
                return Err(bad(format!(
                    "{} is a run of another config (config hash {}) than {} ({})",
                    part.display(),
                    found.config_hash(),
                    first_part.display(),
                    first.config_hash()
                )));
            }
            Some(_) => {}
            None => cfg = Some((found, part)),
        }
        let (cfg, _) = cfg.as_ref().expect("set above");
        for trial in trial_checkpoints(part).map_err(Failure::usage)? {
            let name = format!("{}_trial{:02}", trial.setting, trial.trial);
            if !cfg.trial_order().contains(&(trial.setting, trial.trial)) {
                return Err(bad(format!("{}: {name} is not a trial of its config", part.display())));
            }
            if trial.generations < cfg.generations {
                return Err(bad(format!(
                    "{}: {name} has {} of {} generations; finish it with `kilobots evolve --resume {}`",
                    part.display(),
                    trial.generations,
                    cfg.generations,
                    part.display()
                )));
            }
            let key = (trial.setting.to_string(), trial.trial);
            if let Some((_, other)) = held.get(&key) {
                return Err(bad(format!("{name} is in both {} and {}", other.display(), part.display())));
            }
            held.insert(key, (trial, part));
        }
    }
    let (cfg, _) = cfg.expect("clap requires at least one part");
    let missing: Vec<String> = cfg
        .trial_order()
        .into_iter()
        .filter(|(s, t)| !held.contains_key(&(s.to_string(), *t)))
        .map(|(s, t): (Setting, usize)| format!("{s}_trial{t:02}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!("no part holds {} of the run's trials: {}", missing.len(), missing.join(", "))));
    }
    Ok((cfg, held.into_values().map(|(t, _)| t).collect()))
}

pub fn merge(args: MergeArgs) -> Result<ExitCode, Failure> {
    let signals = StopSignals::install();
    let (cfg, trials) = gather(&args.parts)?;
    let jobs = super::RunArgs { jobs: args.jobs, ..Default::default() }.jobs().map_err(Failure::usage)?;
    super::check_out(&args.out)?;
    if args.parts.iter().any(|p| p.canonicalize().ok() == args.out.canonicalize().ok()) {
        return Err(Failure::usage(BadArgument::new("--out", "must be a folder of its own, not one of the parts")));
    }
    let folder = RunFolder::open(&args.out, &cfg, OpenMode::Fresh).map_err(Failure::usage)?;
    for trial in &trials {
        folder.adopt(trial).map_err(Failure::runtime)?;
    }
    let journal = folder.journal(1).map_err(Failure::runtime)?;
    let out = &args.out;
    let bag_failed = |e| Failure::runtime(format!("{}/bag: {e}", out.display()));
    let bag = BagWriter::start(out, &cfg, &args.record).map_err(bag_failed)?;
    let recording = Recording { mode: &args.record, beside: bag.as_ref(), live: None };
    let transport = Transport::Embedded { jobs, slice: None };
    let results = run_and_write(&cfg, &transport, recording, args.quiet, out, &journal, signals.cancel())?;
    if let Some(bag) = bag {
        bag.finish(&results).map_err(bag_failed)?;
    }
    if let Some(code) = signals.exit_code() {
        return Ok(code);
    }
    if !args.quiet {
        eprintln!("merged {} parts ({} trials) into {}", args.parts.len(), trials.len(), out.display());
        summary(&results);
    }
    Ok(ExitCode::SUCCESS)
}
