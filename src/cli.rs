//! The `kilobots` command line.

use crate::evolve::{self, GenerationRecord, Progress, TrialResult};
use crate::experiment::{EvaluationMode, ExperimentConfig, Overrides, PAPER_EXPERIMENTS, PRESETS};
use crate::output;
use crate::setting::PAPER_SETTINGS;
use clap::{Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use kilobot_sim_node::PhysicsBackend;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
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
    /// generations.csv, populations/, figures/, report.md and bag/ into the output folder.
    Evolve(EvolveArgs),
    /// Run all six settings of one or all experiments of the paper, then
    /// draw the figures and write report.md (per experiment, and a summary for all).
    Reproduce(ReproduceArgs),
    /// Redraw every figure and report.md of existing results (a folder of
    /// `evolve` or `reproduce`).
    Plot {
        /// The results folder.
        dir: PathBuf,
    },
    /// Run one evaluation (or a few) of a given LUT or population and print
    /// the fitness and behavioural metrics.
    Evaluate(EvaluateArgs),
    /// Compare evolution runs side by side: LABEL=RUN_DIR arguments; writes
    /// OUT/comparison.{png,svg} and OUT/compare.md.
    Compare {
        /// Output folder.
        #[arg(long, short = 'o')]
        out: PathBuf,
        /// Runs to compare, each LABEL=RUN_DIR (a folder written by `evolve`).
        #[arg(required = true)]
        runs: Vec<String>,
    },
    /// Print a bag's topics, types, message counts, duration and config.
    Inspect {
        /// A bag folder (OUT/bag) or its .mcap file.
        bag: PathBuf,
        /// Also print the resolved config stored in the bag.
        #[arg(long)]
        config: bool,
        /// Read a cut-short bag (a killed run) record by record, up to its last complete chunk.
        #[arg(long)]
        recover: bool,
    },
    /// Replay a recorded bag: `--publish` plays it on ROS 2 with /clock,
    /// `--render OUT.gif` draws the arena, robots, headings and lights.
    Replay {
        /// A bag folder (OUT/bag) or its .mcap file.
        bag: PathBuf,
        /// Write an animated GIF of the recorded poses.
        #[arg(long, required_unless_present = "publish")]
        render: Option<PathBuf>,
        /// Publish the bag's topics on ROS 2, with /clock.
        #[arg(long)]
        publish: bool,
        /// Playback speed for --publish: 1 is real time (sim time), 0 as fast as possible.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Milliseconds to wait after creating the publishers, so that subscribers match.
        #[arg(long, default_value_t = 1500)]
        settle_ms: u64,
        /// Let DDS use every network interface (default: loopback only).
        #[arg(long)]
        lan: bool,
        /// Draw every this many recorded ticks.
        #[arg(long, default_value_t = 50)]
        every: usize,
    },
    /// List the presets and the parameter settings.
    Presets,
}

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// A preset name or a YAML config file.
    pub experiment: String,
    /// A LUT file (rows:, genes:, or a list of 20 numbers) or a population
    /// file from `evolve` (populations/*.json).
    #[arg(long)]
    pub lut: String,
    /// Setting (default: the experiment's first).
    #[arg(long, short = 's')]
    pub setting: Option<String>,
    /// With a population file: put its fittest individual on every robot
    /// instead of individual i on robot i.
    #[arg(long)]
    pub best: bool,
    /// Independent placements to evaluate (seeds 0..K of the trial seed).
    #[arg(long, default_value_t = 1)]
    pub evaluations: u64,
    /// Trial seed of the placements and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Ticks per evaluation.
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Number of robots (a single LUT runs on every robot).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Physics backend: kinematic or rapier2d.
    #[arg(long, value_parser = parse_backend)]
    pub physics: Option<PhysicsBackend>,
    /// Write an animated GIF of the first evaluation.
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Ticks between two frames of the GIF.
    #[arg(long, default_value_t = 50)]
    pub render_every: u64,
}

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// exp1a, exp1b, exp2a, exp2b, or all.
    pub experiment: String,
    /// Output folder; each experiment goes into DIR/<experiment>.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(clap::Args, Debug)]
pub struct EvolveArgs {
    /// A preset name (exp1a, exp1b, exp2a, exp2b, exp1a-clonal, exp1b-k5) or a YAML config file.
    pub experiment: String,
    /// Setting(s) to run, e.g. N or O,NDM (default: the preset's list).
    #[arg(long = "setting", short = 's', value_delimiter = ',')]
    pub settings: Vec<String>,
    /// Output folder (default: results/<experiment name>).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// embedded (in-process, parallel: the default) or ros2 (the whole ROS 2
    /// graph in this process, evaluations in lockstep over DDS).
    #[arg(long, default_value = "embedded", value_parser = ["embedded", "ros2"])]
    pub transport: String,
    #[command(flatten)]
    pub graph: GraphArgs,
    /// What goes into the rosbag2 bag OUT/bag: none, stats (GA statistics
    /// and LUTs of every generation), final (stats, plus the full traffic
    /// of each trial's final generation), all (every generation's traffic)
    /// or gens=0,10,149.
    #[arg(long, default_value = "final")]
    pub record: crate::record::RecordMode,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Options of the ROS 2 graph.
#[derive(clap::Args, Debug, Clone)]
pub struct GraphArgs {
    /// Robots that get no LUT controller from us (e.g. 3,7 or 0-4): drive
    /// them with your own node (see CONTROLLERS.md).
    #[arg(long, default_value = "")]
    pub external_robots: String,
    /// Let DDS use every network interface (default: loopback only).
    #[arg(long)]
    pub lan: bool,
}

impl GraphArgs {
    /// The external robots, validated against the robot count.
    pub fn external(&self, robots: usize) -> Result<Vec<usize>, String> {
        kilobot_ros::args::parse_robots(&self.external_robots, robots).map_err(|e| format!("--external-robots: {e}"))
    }

    pub fn reach(&self) -> kilobot_ros::net::Reach {
        kilobot_ros::net::Reach::from_env(self.lan)
    }
}

/// Overrides and run options shared by `evolve` and `reproduce`.
#[derive(clap::Args, Debug)]
pub struct CommonArgs {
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
    /// No progress output.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

fn parse_backend(s: &str) -> Result<PhysicsBackend, String> {
    match s {
        "kinematic" => Ok(PhysicsBackend::Kinematic),
        "rapier2d" => Ok(PhysicsBackend::Rapier2d),
        _ => Err(format!("unknown physics backend '{s}': kinematic or rapier2d")),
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
        Command::Reproduce(args) => reproduce(args),
        Command::Plot { dir } => plot(&dir),
        Command::Evaluate(args) => evaluate(args),
        Command::Inspect { bag, config, recover } => inspect(&bag, config, recover),
        Command::Replay { bag, render, every, publish, rate, settle_ms, lan } => {
            if !(rate.is_finite() && rate >= 0.0) {
                return fail(format!("--rate: must be a number >= 0, got {rate}"));
            }
            if let Some(render) = &render {
                if render.extension().is_none_or(|e| e != "gif") {
                    return fail(format!("--render: {} must end in .gif", render.display()));
                }
                if every == 0 {
                    return fail("--every: must be at least 1");
                }
                match crate::replay::render(&bag, render, every) {
                    Ok(n) => eprintln!("wrote {} ({n} frames)", render.display()),
                    Err(e) => return fail(e),
                }
            }
            if publish {
                let reach = kilobot_ros::net::Reach::from_env(lan);
                match crate::ros::publish_bag(&bag, rate, std::time::Duration::from_millis(settle_ms), reach) {
                    Ok(n) => eprintln!("published {n} messages"),
                    Err(e) => return fail(e),
                }
            }
            ExitCode::SUCCESS
        }
        Command::Compare { out, runs } => compare(&out, &runs),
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
    println!("settings: {} (paper), and B, BD, BM, BDM (blind control)", PAPER_SETTINGS.join(", "));
    println!("  O: light deficit as read, N: light normalised to the distance range, B: no light term");
    println!("  D: mean of the neighbour distances instead of their sum;  M: 2% mutation");
}

/// Prints `error: message` and returns exit code 2.
pub fn fail(message: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(EXIT_USAGE)
}

/// The overrides the common flags ask for.
pub fn overrides(settings: Vec<String>, c: &CommonArgs) -> Overrides {
    Overrides {
        settings,
        trials: c.trials,
        generations: c.generations,
        ticks: c.ticks,
        robots: c.robots,
        seed: c.seed,
        physics: c.physics,
        evaluation: c.evaluation,
        evaluations_per_generation: c.evaluations_per_generation,
        tournament_size: c.tournament_size,
        elites: c.elites,
        crossover_rate: c.crossover_rate,
        mutation_rate: c.mutation_rate,
        alpha: c.alpha,
        max_k: c.max_k,
    }
}

/// Loads `experiment` and applies the overrides; an error is the line to print.
pub fn resolve(experiment: &str, o: &Overrides) -> Result<ExperimentConfig, String> {
    let cfg = ExperimentConfig::load(experiment).map_err(|e| e.to_string())?;
    cfg.with_overrides(o).map_err(|e| e.to_string())
}

pub fn jobs(c: &CommonArgs) -> Result<usize, String> {
    match c.jobs {
        Some(0) => Err("--jobs: must be at least 1".into()),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)),
    }
}

pub fn check_out(out: &Path) -> Result<(), String> {
    if out.exists() && !out.is_dir() {
        return Err(format!("--out: {} exists and is not a folder", out.display()));
    }
    Ok(())
}

/// Exit code of a run stopped by Ctrl-C (128 + SIGINT), after writing what it had.
const EXIT_INTERRUPTED: u8 = 130;

/// First Ctrl-C: finish the current generations, write results and the bag,
/// exit 130. A second Ctrl-C ends the process at once.
fn catch_ctrl_c() {
    let _ = ctrlc::set_handler(|| {
        if evolve::INTERRUPTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(EXIT_INTERRUPTED as i32);
        }
        eprintln!(
            "\ninterrupted: finishing the current generation, then writing the results and the bag (Ctrl-C again to quit now)"
        );
    });
}

fn evolve(args: EvolveArgs) -> ExitCode {
    catch_ctrl_c();
    let prepared = (|| {
        let cfg = resolve(&args.experiment, &overrides(args.settings.clone(), &args.common))?;
        let jobs = jobs(&args.common)?;
        let out = args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
        check_out(&out)?;
        let external = args.graph.external(cfg.sim.robots.count)?;
        let transport = match args.transport.as_str() {
            "ros2" => Transport::Ros2 { external, reach: args.graph.reach() },
            _ if !external.is_empty() => return Err("--external-robots needs --transport ros2".into()),
            _ => Transport::Embedded { jobs },
        };
        Ok::<_, String>((cfg, transport, out))
    })();
    let (cfg, transport, out) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    match run_and_write(&cfg, &transport, &args.record, args.common.quiet, &out) {
        Ok(results) => {
            // The ROS 2 transport recorded what crossed DDS while it ran.
            let embedded = matches!(transport, Transport::Embedded { .. });
            if let Err(e) =
                embedded.then(|| crate::record::record(&out, &cfg, &results, &args.record)).unwrap_or(Ok(()))
            {
                eprintln!("error: writing the bag into {}/bag: {e}", out.display());
                return ExitCode::FAILURE;
            }
            if evolve::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
                eprintln!("stopped by Ctrl-C; wrote what had run into {}", out.display());
                return ExitCode::from(EXIT_INTERRUPTED);
            }
            if !args.common.quiet {
                if args.record != crate::record::RecordMode::None {
                    let size = std::fs::metadata(out.join("bag/bag_0.mcap")).map(|m| m.len()).unwrap_or(0);
                    eprintln!(
                        "recorded {}/bag ({:.1} MB, --record {:?})",
                        out.display(),
                        size as f64 / 1e6,
                        args.record
                    );
                }
                summary(&results);
            }
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}

/// The in-process graph, recording what crosses DDS into `out/bag` as it runs.
fn ros_with_recording(
    cfg: &ExperimentConfig,
    external: &[usize],
    reach: kilobot_ros::net::Reach,
    progress: &dyn evolve::Progress,
    record: &crate::record::RecordMode,
    out: &Path,
) -> Result<Vec<TrialResult>, evolve::EvolveError> {
    let t = |e: String| evolve::EvolveError::Transport(e);
    let recording = crate::ros::LiveRecording::start(cfg, reach, record, &out.join("bag")).map_err(t)?;
    let results = crate::ros::run_experiment_in_process_graph(cfg, external, reach, progress, recording.as_ref());
    if let Some(r) = recording {
        r.finish().map_err(t)?;
    }
    results
}

/// Where evaluations run.
pub enum Transport {
    /// In this process, `jobs` threads.
    Embedded { jobs: usize },
    /// Over a ROS 2 graph started in this process.
    Ros2 { external: Vec<usize>, reach: kilobot_ros::net::Reach },
}

/// Runs every setting and trial of `cfg` and writes the results into `out`.
fn run_and_write(
    cfg: &ExperimentConfig,
    transport: &Transport,
    record: &crate::record::RecordMode,
    quiet: bool,
    out: &Path,
) -> Result<Vec<TrialResult>, ExitCode> {
    let jobs = match transport {
        Transport::Embedded { jobs } => *jobs,
        Transport::Ros2 { .. } => 1,
    };
    let settings = cfg.settings.join(",");
    let total_trials = cfg.settings.len() * cfg.trials;
    let evaluations = cfg.evaluations_per_generation
        * if cfg.evaluation == EvaluationMode::Clonal { cfg.sim.robots.count } else { 1 };
    let robot_ticks =
        (total_trials * cfg.generations * evaluations) as f64 * cfg.sim.ticks as f64 * cfg.sim.robots.count as f64;
    if !quiet {
        eprintln!(
            "kilobots {}: settings {settings}, {} trials x {} generations x {} evaluations x {} ticks, {} robots, {:?} physics, seed {}, {jobs} jobs -> {}",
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
    let progress = Bars::new(total_trials, cfg.generations, quiet);
    let results = match transport {
        Transport::Embedded { jobs } => evolve::run_experiment(cfg, *jobs, &progress),
        Transport::Ros2 { external, reach } => ros_with_recording(cfg, external, *reach, &progress, record, out),
    }
    .map_err(fail)?;
    progress.finish();
    let secs = started.elapsed().as_secs_f64();
    if let Err(e) = output::write_all(out, cfg, &results) {
        eprintln!("error: writing results into {}: {e}", out.display());
        return Err(ExitCode::FAILURE);
    }
    if !quiet {
        eprintln!(
            "done in {secs:.1} s ({:.2} M robot-ticks/s); wrote {}/config.yaml, generations.csv, populations/, figures/, report.md",
            robot_ticks / secs / 1e6,
            out.display()
        );
    }
    Ok(results)
}

fn reproduce(args: ReproduceArgs) -> ExitCode {
    let names: Vec<&str> = match args.experiment.as_str() {
        "all" => PAPER_EXPERIMENTS.to_vec(),
        name if PAPER_EXPERIMENTS.contains(&name) => vec![name],
        other => {
            return fail(format!("unknown experiment '{other}': one of {}, or all", PAPER_EXPERIMENTS.join(", ")));
        }
    };
    let settings: Vec<String> = PAPER_SETTINGS.iter().map(|s| s.to_string()).collect();
    let prepared = (|| {
        let o = overrides(settings.clone(), &args.common);
        let cfgs = names.iter().map(|n| resolve(n, &o)).collect::<Result<Vec<_>, _>>()?;
        let jobs = jobs(&args.common)?;
        check_out(&args.out)?;
        Ok::<_, String>((cfgs, jobs))
    })();
    let (cfgs, jobs) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let started = Instant::now();
    let mut all = Vec::new();
    for cfg in &cfgs {
        match run_and_write(
            cfg,
            &Transport::Embedded { jobs },
            &crate::record::RecordMode::None,
            args.common.quiet,
            &args.out.join(&cfg.name),
        ) {
            Ok(results) => all.push((cfg.clone(), results)),
            Err(code) => return code,
        }
    }
    if cfgs.len() > 1 {
        let text = crate::report::summary_report(&all, started.elapsed().as_secs_f64());
        if let Err(e) = std::fs::write(args.out.join("report.md"), text) {
            eprintln!("error: writing {}/report.md: {e}", args.out.display());
            return ExitCode::FAILURE;
        }
    }
    if !args.common.quiet {
        eprintln!("reproduction done in {:.1} s; see {}", started.elapsed().as_secs_f64(), args.out.display());
    }
    ExitCode::SUCCESS
}

fn evaluate(args: EvaluateArgs) -> ExitCode {
    use crate::lutfile::{self, LutSource};
    use crate::setting::Setting;
    let prepared = (|| {
        let o = Overrides { ticks: args.ticks, robots: args.robots, physics: args.physics, ..Overrides::default() };
        let mut cfg = resolve(&args.experiment, &o)?;
        let source = lutfile::read(&args.lut)?;
        let n = cfg.sim.robots.count;
        let swarm: Vec<Vec<f64>> = match source {
            LutSource::Single(g) => vec![g; n],
            LutSource::Population(pop) if args.best => {
                let best = pop.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|p| p.0.clone()).unwrap_or_default();
                vec![best; n]
            }
            LutSource::Population(pop) => {
                if args.robots.is_none() {
                    cfg.sim.robots.count = pop.len();
                    cfg.validate().map_err(|e| e.to_string())?;
                } else if pop.len() != n {
                    return Err(format!(
                        "--lut: the population has {} individuals but --robots is {n}; drop --robots or use --best",
                        pop.len()
                    ));
                }
                pop.into_iter().map(|p| p.0).collect()
            }
        };
        let setting: Setting = match &args.setting {
            Some(s) => s.parse().map_err(|e: String| format!("--setting: {e}"))?,
            None => cfg.parsed_settings()[0],
        };
        if args.evaluations == 0 {
            return Err("--evaluations: must be at least 1".into());
        }
        if args.render_every == 0 {
            return Err("--render-every: must be at least 1".into());
        }
        if let Some(r) = &args.render
            && r.extension().is_none_or(|e| e != "gif")
        {
            return Err(format!("--render: {} must end in .gif", r.display()));
        }
        Ok::<_, String>((cfg, swarm, setting))
    })();
    let (cfg, swarm, setting) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let mut evaluator = match crate::Evaluator::new(&cfg, &setting) {
        Ok(e) => e,
        Err(e) => return fail(e),
    };
    println!("evaluation  group_performance  mean_fitness  phototaxis  largest_cluster  clusters  light_distance_m");
    let mut photo = Vec::new();
    for k in 0..args.evaluations {
        let seed = kilobot_sim_node::EvaluationSeed { trial_seed: args.seed, index: k };
        let mut frames = Vec::new();
        let every = args.render_every;
        let link = cfg.metrics.cluster_link_m;
        let want = args.render.is_some() && k == 0;
        let outcome = evaluator.evaluate_observed(&swarm, seed, |sim| {
            if want && (sim.tick() % every == 0 || sim.tick() == sim.config().ticks) {
                frames.push(crate::snapshot::Frame {
                    tick: sim.tick(),
                    poses: sim.poses().to_vec(),
                    lights: sim.lights().to_vec(),
                    clusters: kilobot_sim_node::cluster_labels(sim.poses(), link, sim.config().arena.size_m),
                });
            }
        });
        let outcome = match outcome {
            Ok(o) => o,
            Err(e) => return fail(e),
        };
        let m = outcome.metrics;
        let g = outcome.group_performance();
        println!(
            "{k:10}  {g:17.1}  {:12.2}  {:10.3}  {:15.3}  {:8}  {:16.3}",
            g / swarm.len() as f64,
            m.phototaxis_fraction,
            m.largest_cluster_fraction,
            m.clusters,
            m.mean_light_distance_m
        );
        photo.push(m.phototaxis_fraction);
        if let Some(path) = args.render.as_ref().filter(|_| want) {
            if let Err(e) = crate::plot::render_gif(path, &frames, cfg.sim.arena.size_m, cfg.sim.robots.radius_m, 80) {
                eprintln!("error: writing {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
            eprintln!("wrote {} ({} frames)", path.display(), frames.len());
        }
    }
    if photo.len() > 1 {
        println!(
            "mean phototaxis fraction over {} evaluations: {:.3}",
            photo.len(),
            photo.iter().sum::<f64>() / photo.len() as f64
        );
    }
    ExitCode::SUCCESS
}

fn compare(out: &Path, specs: &[String]) -> ExitCode {
    let mut runs = Vec::new();
    for spec in specs {
        let Some((label, dir)) = spec.rsplit_once('=') else {
            return fail(format!("'{spec}': a run is LABEL=RUN_DIR"));
        };
        match output::read_run(Path::new(dir)) {
            Ok((cfg, results)) => runs.push(crate::compare::Run { label: label.to_string(), cfg, results }),
            Err(e) => return fail(e),
        }
    }
    let title = runs[0].cfg.name.clone();
    let md = match crate::compare::compare(&runs, out, &title) {
        Ok(md) => md,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::write(out.join("compare.md"), md) {
        eprintln!("error: writing {}/compare.md: {e}", out.display());
        return ExitCode::FAILURE;
    }
    eprintln!("wrote {}/comparison.png, comparison.svg, compare.md", out.display());
    ExitCode::SUCCESS
}

fn inspect(bag: &Path, show_config: bool, recover: bool) -> ExitCode {
    let read = if recover { crate::bag::recover(bag) } else { crate::bag::inspect(bag) };
    let info = match read.map_err(|e| if recover { e } else { format!("{e} (try --recover)") }) {
        Ok(i) => i,
        Err(e) => return fail(e),
    };
    let secs = info.end_ns.saturating_sub(info.start_ns) as f64 / 1e9;
    println!("bag: {}", bag.display());
    println!(
        "messages: {}  topics: {}  sim time: {:.1} s to {:.1} s ({secs:.1} s)",
        info.message_count,
        info.topics.len(),
        info.start_ns as f64 / 1e9,
        info.end_ns as f64 / 1e9
    );
    let width = info.topics.iter().map(|t| t.0.len()).max().unwrap_or(5);
    for (topic, ty, n) in &info.topics {
        println!("  {topic:width$}  {n:>9}  {ty}");
    }
    match (&info.config, show_config) {
        (Some(c), true) => println!("config:\n{c}"),
        (Some(c), false) => println!("config: {} lines stored (--config prints it)", c.lines().count()),
        (None, _) => println!("config: none stored"),
    }
    ExitCode::SUCCESS
}

fn plot(dir: &Path) -> ExitCode {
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
        return fail(format!("{}: no results here (no config.yaml in it or its sub-folders)", dir.display()));
    }
    let mut all = Vec::new();
    for f in &folders {
        let (cfg, results) = match output::read_run(f) {
            Ok(r) => r,
            Err(e) => return fail(e),
        };
        if let Err(e) = output::draw_figures(f, &cfg, &results).and_then(|_| {
            std::fs::write(f.join("report.md"), crate::report::experiment_report(&cfg, &results, "figures"))
        }) {
            eprintln!("error: drawing into {}: {e}", f.display());
            return ExitCode::FAILURE;
        }
        eprintln!("redrew {}/figures and report.md", f.display());
        all.push((cfg, results));
    }
    if !single && all.len() > 1 {
        let _ = std::fs::write(dir.join("report.md"), crate::report::summary_report(&all, f64::NAN));
        eprintln!("wrote {}/report.md", dir.display());
    }
    ExitCode::SUCCESS
}

/// Final-generation means per setting, on stdout.
pub fn summary(results: &[TrialResult]) {
    println!("setting  first_group_perf  last_group_perf  last_phototaxis  last_largest_cluster");
    let mut settings: Vec<&str> = results.iter().map(|r| r.setting.as_str()).collect();
    settings.dedup();
    for s in settings {
        let trials: Vec<&TrialResult> = results.iter().filter(|r| r.setting == s).collect();
        let mean = |f: &dyn Fn(&TrialResult) -> f64| trials.iter().map(|t| f(t)).sum::<f64>() / trials.len() as f64;
        let first = mean(&|t| t.generations[0].group_performance);
        let last = |t: &TrialResult| t.generations.last().cloned().expect("at least one generation");
        println!(
            "{s:7}  {first:16.1}  {:15.1}  {:15.3}  {:20.3}",
            mean(&|t| last(t).group_performance),
            mean(&|t| last(t).metrics.phototaxis_fraction),
            mean(&|t| last(t).metrics.largest_cluster_fraction)
        );
    }
}

/// Progress: indicatif bars on a terminal, a plain line per finished trial otherwise.
pub struct Bars {
    bars: Option<(MultiProgress, ProgressBar, ProgressBar)>,
    plain: bool,
    total: usize,
    done: Mutex<usize>,
}

impl Bars {
    pub fn new(trials: usize, generations: usize, quiet: bool) -> Bars {
        let tty = std::io::stderr().is_terminal();
        let bars = (!quiet && tty).then(|| {
            let mp = MultiProgress::new();
            let style = |t: &str| ProgressStyle::with_template(t).expect("valid template").progress_chars("=> ");
            let tb = mp.add(ProgressBar::new(trials as u64));
            tb.set_style(style("trials      [{bar:40}] {pos}/{len} {msg}"));
            let gb = mp.add(ProgressBar::new((trials * generations) as u64));
            gb.set_style(style("generations [{bar:40}] {pos}/{len} {per_sec} eta {eta}"));
            (mp, tb, gb)
        });
        Bars { bars, plain: !quiet && !tty, total: trials, done: Mutex::new(0) }
    }

    pub fn finish(&self) {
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
        let (first, last) = (&r.generations[0], r.generations.last().expect("at least one generation"));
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
