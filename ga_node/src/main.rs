//! The GA as a ROS 2 node: per generation it loads every LUT over set_lut,
//! calls /kilobots/evaluate, breeds; it writes the same config.yaml,
//! generations.csv, populations/, figures and report.md as `kilobots
//! evolve`, and records the bag from DDS. One setting per graph (the
//! simulator and controllers score and drive with it).

use clap::Parser;
use kilobot_bag::RecordMode;
use kilobot_evolve::exit::{BadArgument, Failure, StopSignals, exit_code};
use kilobot_evolve::{ExperimentConfig, Hooks, RunOptions, Setting};
use kilobot_report::checkpoint::{FolderArgs, RunFolder};
use kilobot_report::progress::{Bars, summary};
use kilobot_ros::args::{GraphArgs, RejoinArgs, ros_args_enclave, strip_ros_args};
use kilobot_ros::controller_node::Lockstep;
use kilobot_ros::graph::GraphOptions;
use kilobot_ros::recorder::LiveRecording;
use std::path::PathBuf;
use std::process::ExitCode;

/// The kilobots GA node: evolution over a running simulator and controllers.
#[derive(Parser, Debug)]
#[command(name = "ga_node", version)]
struct Args {
    /// A preset name or a YAML config file (the same as the other nodes').
    #[arg(required_unless_present = "resume")]
    experiment: Option<String>,
    /// The one setting of this graph (default: the experiment's first).
    #[arg(long, short = 's')]
    setting: Option<Setting>,
    /// Output folder (default: results/NAME, NAME the experiment's name).
    #[arg(long, short = 'o')]
    out: Option<PathBuf>,
    #[command(flatten)]
    graph: GraphArgs,
    #[command(flatten)]
    rejoin: RejoinArgs,
    /// Dispatch evaluations over every simulator worker announced on
    /// /kilobots/workers with this run's configuration (each started with
    /// --namespace NS, on this host or, with --lan, others), the trials side
    /// by side. The bag is then written from the evaluations' seeds, as the
    /// embedded run writes it. Default: one simulator with bare names.
    #[arg(long)]
    workers: bool,
    /// With --workers: wait for this many workers to join before the first
    /// evaluation (at most a minute); later ones still get work as they come.
    #[arg(long, default_value_t = 1, requires = "workers")]
    min_workers: usize,
    /// What goes into OUT/bag, as recorded from DDS: none, stats, final, all or gens=LIST.
    #[arg(long, default_value = "final")]
    record: RecordMode,
    #[command(flatten)]
    run: RunOptions,
    #[command(flatten)]
    folder: FolderArgs,
}

fn run(mut args: Args) -> Result<ExitCode, Failure> {
    let signals = StopSignals::install();
    args.run.overrides.settings = args.setting.into_iter().collect();
    let (mut cfg, out) = match &args.folder.resume {
        Some(dir) => (RunFolder::resumed_config(dir).map_err(Failure::usage)?, dir.clone()),
        None => {
            let experiment = args.experiment.as_deref().expect("clap requires it without --resume");
            let cfg = ExperimentConfig::resolve(experiment, &args.run.overrides).map_err(Failure::usage)?;
            let out = args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
            (cfg, out)
        }
    };
    if cfg.settings.len() > 1 {
        cfg.settings.truncate(1);
    }
    let setting = cfg.settings[0];
    let external = args.graph.external(cfg.sim.robots.count).map_err(Failure::usage)?;
    if out.exists() && !out.is_dir() {
        return Err(Failure::usage(BadArgument::new("--out", format!("{} exists and is not a folder", out.display()))));
    }
    let folder = RunFolder::open(&out, &cfg, args.folder.mode()).map_err(Failure::usage)?;
    let journal = folder.journal(args.folder.checkpoint_every as usize).map_err(Failure::runtime)?;
    let progress = Bars::new(cfg.trials, cfg.generations, args.run.quiet);
    let graph = GraphOptions {
        external,
        reach: args.graph.reach(),
        security: args.graph.security().map_err(Failure::usage)?,
        lockstep: Lockstep::default(),
        patience: args.rejoin.patience(),
        // Workers: none of its own, every one it hears.
        simulators: args.workers.then_some(0),
        quiet: args.run.quiet,
        min_workers: args.min_workers,
        rmw: args.graph.reach.rmw().map_err(Failure::usage)?,
        zenoh: args.graph.reach.zenoh(),
        zenoh_session: Default::default(),
    };
    graph.check_security(&cfg, false, args.record != RecordMode::None).map_err(Failure::usage)?;
    let _router = kilobot_ros::graph::serve_zenoh_router(&graph).map_err(Failure::runtime)?;
    // Over Zenoh ga_node hands the evaluations out as to workers (every
    // simulator announces itself as one), so its bag is written from the seeds.
    let live = graph.records_live() && graph.rmw == kilobot_ros::rmw::Rmw::Dds;
    let recording = match live {
        false => None,
        true => LiveRecording::start(&cfg, &graph, &args.record, &out.join("bag"))
            .map_err(|e| Failure::runtime(format!("starting the recorder: {e}")))?,
    };
    let hooks = Hooks { progress: &progress, journal: &journal, cancel: signals.cancel() };
    let results = match live {
        false => kilobot_ros::graph::run_setting_on_workers(&cfg, &setting, &graph, hooks),
        true => kilobot_ros::graph::run_setting_on_graph(&cfg, &setting, &graph, hooks, recording.as_ref()),
    };
    if let Some(r) = recording {
        r.finish().map_err(|e| Failure::runtime(format!("{}/bag: {e}", out.display())))?;
    }
    let results = results.map_err(Failure::runtime)?;
    if !live {
        kilobot_ros::record::record(&out, &cfg, &results, &args.record)
            .map_err(|e| Failure::runtime(format!("{}/bag: {e}", out.display())))?;
    }
    progress.finish();
    journal.sync().map_err(|e| Failure::runtime(format!("syncing the checkpoints: {e}")))?;
    kilobot_report::output::write_all(&out, &cfg, &results)
        .map_err(|e| Failure::runtime(format!("writing results into {}: {e}", out.display())))?;
    if let Some(code) = signals.exit_code() {
        eprintln!("stopped; wrote what had run into {} (continue with --resume {})", out.display(), out.display());
        return Ok(code);
    }
    if !args.run.quiet {
        summary(&results);
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let mut args = Args::parse_from(strip_ros_args(std::env::args()));
    args.graph.reach.enclave = args.graph.reach.enclave.or_else(|| ros_args_enclave(std::env::args()));
    exit_code(run(args))
}
