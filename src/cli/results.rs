//! The commands about results on disk: `reproduce` (the paper's
//! experiments, all six settings), `plot` (redraw a run), `compare` (runs
//! side by side) and `presets`.

use super::evolve::{Recording, TransportArgs, run_and_write};
use super::{RunArgs, check_out};
use kilobot_bag::RecordMode;
use kilobot_evolve::exit::{BadArgument, Failure, StopSignals};
use kilobot_evolve::experiment::{PAPER_EXPERIMENTS, PRESETS};
use kilobot_evolve::setting::PAPER_SETTINGS;
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_report::checkpoint::{OpenMode, RunFolder};
use kilobot_report::{compare as cmp, output, report};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// exp1a, exp1b, exp2a, exp2b, or all.
    pub experiment: String,
    /// Output folder; each experiment goes into DIR/EXPERIMENT.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// Continue a reproduction that was stopped: each experiment whose
    /// folder holds checkpoints resumes, the others start.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Replace what the experiments' folders hold, even runs of another config.
    #[arg(long)]
    pub force: bool,
    /// Sync each trial's checkpoint to disk every N generations.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every: u64,
}

fn write(path: PathBuf, text: String) -> Result<(), Failure> {
    std::fs::write(&path, text).map_err(|e| Failure::runtime(format!("writing {}: {e}", path.display())))
}

pub fn reproduce(mut args: ReproduceArgs) -> Result<ExitCode, Failure> {
    let names: Vec<&str> = match args.experiment.as_str() {
        "all" => PAPER_EXPERIMENTS.to_vec(),
        name if PAPER_EXPERIMENTS.contains(&name) => vec![name],
        other => {
            let known = PAPER_EXPERIMENTS.join(", ");
            return Err(Failure::usage(format!("unknown experiment '{other}': one of {known}, or all")));
        }
    };
    args.run.overrides.settings = PAPER_SETTINGS.to_vec();
    let cfgs = names
        .iter()
        .map(|n| ExperimentConfig::resolve(n, &args.run.overrides))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::usage)?;
    let jobs = args.run.jobs().map_err(Failure::usage)?;
    check_out(&args.out)?;
    let signals = StopSignals::install();
    let started = Instant::now();
    let mut all = Vec::new();
    for cfg in &cfgs {
        let out = args.out.join(&cfg.name);
        let mode = match (args.resume, args.force) {
            (true, _) if out.join("checkpoints/run.yaml").exists() => OpenMode::Resume,
            (_, true) => OpenMode::Force,
            _ => OpenMode::Fresh,
        };
        let folder = RunFolder::open(&out, cfg, mode).map_err(Failure::usage)?;
        let journal = folder.journal(args.checkpoint_every as usize).map_err(Failure::runtime)?;
        let transport = args.transport.choose(cfg, jobs, args.run.quiet, &RecordMode::None)?;
        let cancel = signals.cancel();
        let results = run_and_write(cfg, &transport, Recording::NONE, args.run.quiet, &out, &journal, cancel)?;
        all.push((cfg.clone(), results));
        if let Some(code) = signals.exit_code() {
            eprintln!("stopped; wrote what had run into {} (continue with --resume)", out.display());
            return Ok(code);
        }
    }
    if cfgs.len() > 1 {
        write(args.out.join("report.md"), report::summary_report(&all, started.elapsed().as_secs_f64()))?;
    }
    if !args.run.quiet {
        eprintln!("reproduction done in {:.1} s; see {}", started.elapsed().as_secs_f64(), args.out.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn plot(dir: &Path) -> Result<ExitCode, Failure> {
    let single = dir.join("config.yaml").exists();
    let folders: Vec<PathBuf> = if single {
        vec![dir.to_path_buf()]
    } else {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.join("config.yaml").exists()).collect())
            .unwrap_or_default();
        v.sort();
        v
    };
    if folders.is_empty() {
        let why = format!("{}: no results here (no config.yaml in it or its sub-folders)", dir.display());
        return Err(Failure::usage(why));
    }
    let mut all = Vec::new();
    for f in &folders {
        let (cfg, results) = output::read_run(f).map_err(Failure::usage)?;
        output::draw_figures(f, &cfg, &results)
            .map_err(|e| Failure::runtime(format!("drawing into {}: {e}", f.display())))?;
        write(f.join("report.md"), report::experiment_report(&cfg, &results, "figures"))?;
        eprintln!("redrew {}/figures and report.md", f.display());
        all.push((cfg, results));
    }
    if !single && all.len() > 1 {
        write(dir.join("report.md"), report::summary_report(&all, f64::NAN))?;
        eprintln!("wrote {}/report.md", dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The (label, folder) of each LABEL=RUN_DIR argument of `compare` and `sensitivity`.
fn labelled(specs: &[String]) -> Result<Vec<(&str, &str)>, Failure> {
    specs
        .iter()
        .map(|spec| {
            spec.rsplit_once('=')
                .ok_or_else(|| Failure::usage(BadArgument::new("runs", format!("'{spec}': a run is LABEL=RUN_DIR"))))
        })
        .collect()
}

pub fn compare(out: &Path, specs: &[String]) -> Result<ExitCode, Failure> {
    let mut runs = Vec::new();
    for (label, dir) in labelled(specs)? {
        let (cfg, results) = output::read_run(Path::new(dir)).map_err(Failure::usage)?;
        runs.push(cmp::Run { label: label.to_string(), cfg, results });
    }
    let title = runs[0].cfg.name.clone();
    let md = cmp::compare(&runs, out, &title).map_err(Failure::runtime)?;
    write(out.join("compare.md"), md)?;
    eprintln!("wrote {}/comparison.png, comparison.svg, compare.md", out.display());
    Ok(ExitCode::SUCCESS)
}

pub fn sensitivity(out: &Path, specs: &[String]) -> Result<ExitCode, Failure> {
    let mut variants = Vec::new();
    for (label, dir) in labelled(specs)? {
        let (cfg, results) = output::read_generations(Path::new(dir)).map_err(Failure::usage)?;
        variants.push(kilobot_report::sensitivity::Variant { label: label.to_string(), cfg, results });
    }
    if let Some(v) = variants.iter().find(|v| v.cfg.task != variants[0].cfg.task) {
        let why = format!("run '{}' evolves another task than run '{}'", v.label, variants[0].label);
        return Err(Failure::usage(BadArgument::new("runs", why)));
    }
    let stem = out.with_extension("");
    kilobot_report::sensitivity::draw(&stem, &variants)
        .map_err(|e| Failure::runtime(format!("drawing {}.png: {e}", stem.display())))?;
    let figure = stem.with_extension("png");
    let name = figure.file_name().and_then(|n| n.to_str()).unwrap_or("figure.png");
    write(out.to_path_buf(), kilobot_report::sensitivity::sensitivity(&variants, Some(name)))?;
    eprintln!("wrote {}, {} and its .svg", out.display(), figure.display());
    Ok(ExitCode::SUCCESS)
}

pub fn presets() -> Result<ExitCode, Failure> {
    println!("presets:");
    for (name, _) in PRESETS {
        let cfg = ExperimentConfig::load(name).map_err(Failure::runtime)?;
        println!(
            "  {name:6} {} ({} ticks, {} generations, {} trials)",
            cfg.description, cfg.sim.ticks, cfg.generations, cfg.trials
        );
    }
    let paper: Vec<String> = PAPER_SETTINGS.iter().map(Setting::to_string).collect();
    println!("settings: {} (paper), and B, BD, BM, BDM (blind control)", paper.join(", "));
    println!("  O: light deficit as read, N: light normalised to the distance range, B: no light term");
    println!("  D: mean of the neighbour distances instead of their sum;  M: 2% mutation");
    Ok(ExitCode::SUCCESS)
}
