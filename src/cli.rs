//! The `kilobots` command line.

use crate::evolve::{self, GenerationRecord, Progress, TrialResult};
use crate::experiment::{EvaluationMode, ExperimentConfig, Overrides, PRESETS};
use crate::output;
use crate::setting::PAPER_SETTINGS;
use clap::{Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use kilobot_sim_node::PhysicsBackend;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

/// Evolve look-up-table controllers for a simulated Kilobot swarm.
#[derive(Parser, Debug)]
#[command(name = "kilobots", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the GA on a preset or config file and write config.yaml,
    /// generations.csv, populations/ and figures/ into the output folder.
    Evolve(EvolveArgs),
    /// List the presets and the parameter settings.
    Presets,
}

#[derive(clap::Args, Debug)]
pub struct EvolveArgs {
    /// A preset name (exp1a, exp1b, exp2a, exp2b) or a YAML config file.
    pub experiment: String,
    /// Setting(s) to run, e.g. N or O,NDM (default: the preset's list).
    #[arg(long = "setting", short = 's', value_delimiter = ',')]
    pub settings: Vec<String>,
    /// Trials per setting.
    #[arg(long)]
    pub trials: Option<usize>,
    /// Generations per trial.
    #[arg(long)]
    pub generations: Option<usize>,
    /// Ticks per evaluation.
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Number of robots (= GA population).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Master seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Physics backend: kinematic or rapier2d.
    #[arg(long, value_parser = parse_backend)]
    pub physics: Option<PhysicsBackend>,
    /// heterogeneous (the paper) or clonal (every robot runs the individual scored).
    #[arg(long)]
    pub evaluation: Option<EvaluationMode>,
    /// Placements per generation, fitness averaged.
    #[arg(long)]
    pub evaluations_per_generation: Option<usize>,
    /// Individuals per tournament.
    #[arg(long)]
    pub tournament_size: Option<usize>,
    /// Individuals copied unchanged into the next generation.
    #[arg(long)]
    pub elites: Option<usize>,
    /// Probability of single-point crossover per child.
    #[arg(long)]
    pub crossover_rate: Option<f64>,
    /// Per-gene mutation probability (settings with M).
    #[arg(long)]
    pub mutation_rate: Option<f64>,
    /// Exponent of the local performance P(k) = max_k k^-alpha.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// P(1), the local performance of the best row.
    #[arg(long)]
    pub max_k: Option<f64>,
    /// Parallel trials (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Output folder (default: results/<experiment name>).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

fn parse_backend(s: &str) -> Result<PhysicsBackend, String> {
    match s {
        "kinematic" => Ok(PhysicsBackend::Kinematic),
        "rapier2d" => Ok(PhysicsBackend::Rapier2d),
        _ => Err(format!(
            "unknown physics backend '{s}': kinematic or rapier2d"
        )),
    }
}

/// Exit code of a bad config or argument (as clap uses for bad arguments).
const EXIT_USAGE: u8 = 2;

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Presets => {
            presets();
            ExitCode::SUCCESS
        }
        Command::Evolve(args) => evolve(args),
    }
}

fn presets() {
    println!("presets:");
    for (name, _) in PRESETS {
        let cfg = ExperimentConfig::load(name).expect("shipped presets are valid");
        println!(
            "  {name:6} {} ({} ticks, {} generations, {} trials)",
            cfg.description, cfg.sim.ticks, cfg.generations, cfg.trials
        );
    }
    println!(
        "settings: {} (paper), and B, BD, BM, BDM (blind control)",
        PAPER_SETTINGS.join(", ")
    );
    println!(
        "  O: light deficit as read, N: light normalised to the distance range, B: no light term"
    );
    println!("  D: mean of the neighbour distances instead of their sum;  M: 2% mutation");
}

fn fail(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(EXIT_USAGE)
}

fn evolve(args: EvolveArgs) -> ExitCode {
    let cfg = match ExperimentConfig::load(&args.experiment) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let overrides = Overrides {
        settings: args.settings.clone(),
        trials: args.trials,
        generations: args.generations,
        ticks: args.ticks,
        robots: args.robots,
        seed: args.seed,
        physics: args.physics,
        evaluation: args.evaluation,
        evaluations_per_generation: args.evaluations_per_generation,
        tournament_size: args.tournament_size,
        elites: args.elites,
        crossover_rate: args.crossover_rate,
        mutation_rate: args.mutation_rate,
        alpha: args.alpha,
        max_k: args.max_k,
    };
    let cfg = match cfg.with_overrides(&overrides) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let jobs = match args.jobs {
        Some(0) => return fail("--jobs: must be at least 1"),
        Some(j) => j,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
    if out.exists() && !out.is_dir() {
        return fail(format!(
            "--out: {} exists and is not a folder",
            out.display()
        ));
    }

    let settings = cfg.settings.join(",");
    let total_trials = cfg.settings.len() * cfg.trials;
    let evaluations = cfg.evaluations_per_generation
        * if cfg.evaluation == EvaluationMode::Clonal {
            cfg.sim.robots.count
        } else {
            1
        };
    let robot_ticks = (total_trials * cfg.generations * evaluations) as f64
        * cfg.sim.ticks as f64
        * cfg.sim.robots.count as f64;
    if !args.quiet {
        eprintln!(
            "kilobots evolve {}: settings {settings}, {} trials x {} generations x {} evaluations x {} ticks, {} robots, {:?} physics, seed {}, {jobs} jobs -> {}",
            cfg.name,
            cfg.trials,
            cfg.generations,
            evaluations,
            cfg.sim.ticks,
            cfg.sim.robots.count,
            cfg.sim.physics.backend,
            cfg.seed,
            out.display()
        );
    }
    let started = Instant::now();
    let progress = Bars::new(total_trials, cfg.generations, args.quiet);
    let results = match evolve::run_experiment(&cfg, jobs, &progress) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    progress.finish();
    let secs = started.elapsed().as_secs_f64();
    if let Err(e) = output::write_all(&out, &cfg, &results) {
        eprintln!("error: writing results into {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    if !args.quiet {
        eprintln!(
            "done in {secs:.1} s ({:.2} M robot-ticks/s); wrote {}/config.yaml, generations.csv, populations/, figures/",
            robot_ticks / secs / 1e6,
            out.display()
        );
        summary(&results);
    }
    ExitCode::SUCCESS
}

/// Final-generation means per setting, on stdout.
fn summary(results: &[TrialResult]) {
    println!("setting  first_group_perf  last_group_perf  last_phototaxis  last_largest_cluster");
    let mut settings: Vec<&str> = results.iter().map(|r| r.setting.as_str()).collect();
    settings.dedup();
    for s in settings {
        let trials: Vec<&TrialResult> = results.iter().filter(|r| r.setting == s).collect();
        let mean = |f: &dyn Fn(&TrialResult) -> f64| {
            trials.iter().map(|t| f(t)).sum::<f64>() / trials.len() as f64
        };
        let first = mean(&|t| t.generations[0].group_performance);
        let last = |t: &TrialResult| {
            t.generations
                .last()
                .cloned()
                .expect("at least one generation")
        };
        println!(
            "{s:7}  {first:16.1}  {:15.1}  {:15.3}  {:20.3}",
            mean(&|t| last(t).group_performance),
            mean(&|t| last(t).metrics.phototaxis_fraction),
            mean(&|t| last(t).metrics.largest_cluster_fraction)
        );
    }
}

/// Progress: indicatif bars on a terminal, a plain line per finished trial otherwise.
struct Bars {
    bars: Option<(MultiProgress, ProgressBar, ProgressBar)>,
    plain: bool,
    total: usize,
    done: Mutex<usize>,
}

impl Bars {
    fn new(trials: usize, generations: usize, quiet: bool) -> Bars {
        let tty = std::io::stderr().is_terminal();
        let bars = (!quiet && tty).then(|| {
            let mp = MultiProgress::new();
            let style = |t: &str| {
                ProgressStyle::with_template(t)
                    .expect("valid template")
                    .progress_chars("=> ")
            };
            let tb = mp.add(ProgressBar::new(trials as u64));
            tb.set_style(style("trials      [{bar:40}] {pos}/{len} {msg}"));
            let gb = mp.add(ProgressBar::new((trials * generations) as u64));
            gb.set_style(style(
                "generations [{bar:40}] {pos}/{len} {per_sec} eta {eta}",
            ));
            (mp, tb, gb)
        });
        Bars {
            bars,
            plain: !quiet && !tty,
            total: trials,
            done: Mutex::new(0),
        }
    }

    fn finish(&self) {
        if let Some((_, tb, gb)) = &self.bars {
            tb.finish();
            gb.finish();
        }
    }
}

impl Progress for Bars {
    fn generation_done(&self, _record: &GenerationRecord) {
        if let Some((_, _, gb)) = &self.bars {
            gb.inc(1);
        }
    }

    fn trial_done(&self, r: &TrialResult) {
        let mut done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        *done += 1;
        let (first, last) = (
            &r.generations[0],
            r.generations.last().expect("at least one generation"),
        );
        let line = format!(
            "trial {}/{}: setting {} trial {} group performance {:.0} -> {:.0}, phototaxis {:.2}, largest cluster {:.2}",
            *done,
            self.total,
            r.setting,
            r.trial,
            first.group_performance,
            last.group_performance,
            last.metrics.phototaxis_fraction,
            last.metrics.largest_cluster_fraction
        );
        if let Some((mp, tb, _)) = &self.bars {
            tb.inc(1);
            let _ = mp.println(line);
        } else if self.plain {
            eprintln!("{line}");
        }
    }
}
