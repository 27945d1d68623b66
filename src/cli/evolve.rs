//! `kilobots evolve`: one experiment, embedded (the default) or over a ROS 2
//! graph in this process, its results written and its bag recorded; and
//! [`run_and_write`], which `reproduce` shares.

use super::{RunArgs, check_out};
use kilobot_bag::RecordMode;
use kilobot_evolve::exit::{BadArgument, Failure, StopSignals};
use kilobot_evolve::{
    Cancel, EvolveError, ExperimentConfig, Hooks, Progress, Setting, Slice, Tee, TrialResult, run_trials,
};
use kilobot_live::{FoxgloveArgs, LiveServer, Show, Watch};
use kilobot_msgs::topics::Topic;
use kilobot_report::checkpoint::{FileJournal, FolderArgs, RunFolder};
use kilobot_report::output;
use kilobot_report::progress::{Bars, summary};
use kilobot_ros::args::{GraphArgs, RejoinArgs};
use kilobot_ros::controller_node::Lockstep;
use kilobot_ros::graph::{GraphOptions, run_experiment_in_process_graph};
use kilobot_ros::record::BagWriter;
use kilobot_ros::recorder::LiveRecording;
use kilobot_ros::rmw::Rmw;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct EvolveArgs {
    /// A preset name (the paper's exp1a, exp1b, exp2a, exp2b, or one beyond the paper such as
    /// exp1a-evolved; an unknown name lists them all) or a YAML config file.
    #[arg(required_unless_present = "resume")]
    pub experiment: Option<String>,
    /// Setting(s) to run, e.g. N or O,NDM (default: the preset's list).
    #[arg(long = "setting", short = 's', value_delimiter = ',')]
    pub settings: Vec<Setting>,
    /// Output folder (default: results/NAME, NAME the experiment's name).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub transport: TransportArgs,
    /// What goes into the rosbag2 bag OUT/bag: none, stats (GA statistics
    /// and LUTs of every generation), final (stats, plus the full traffic
    /// of each trial's final generation), all (every generation's traffic)
    /// or gens=0,10,149.
    #[arg(long, default_value = "final")]
    pub record: RecordMode,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub folder: FolderArgs,
    #[command(flatten)]
    pub live: FoxgloveArgs,
    /// With --foxglove, which evaluations are streamed: latest (the newest
    /// generation finished, each time the one before has played), final
    /// (each trial's final generation, as --record final records it),
    /// stats (none: every generation's statistics and population only).
    #[arg(long, value_enum, value_name = "WHAT", default_value_t = Show::Latest, requires = "foxglove")]
    pub foxglove_show: Show,
    /// Run only slice I of N of the run's (setting, trial) pairs (from 0:
    /// the k-th pair belongs to slice k mod N), as one job of a cluster
    /// sweep; `kilobots merge` joins the slices' folders into the whole
    /// run. A slice writes no bag (the merge writes the run's); `--resume`
    /// continues the slice its folder holds.
    #[arg(long, value_name = "I/N")]
    pub trial_slice: Option<Slice>,
}

/// Where a run's evaluations go: `--transport` and the graph's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct TransportArgs {
    /// Where the evaluations run.
    #[arg(long, value_enum, default_value_t = TransportKind::Embedded)]
    pub transport: TransportKind,
    #[command(flatten)]
    pub graph: GraphArgs,
    /// With --transport ros2: how our controllers talk to the simulator,
    /// one message per tick for the whole swarm, or each robot on its own topics.
    #[arg(long, value_enum, default_value_t = Lockstep::Swarm)]
    pub lockstep: Lockstep,
    #[command(flatten)]
    pub rejoin: RejoinArgs,
    /// With --transport ros2: start N simulator workers (with their
    /// controllers, namespaces /sim_0, /sim_1, ...) and dispatch the
    /// evaluations over them and over any other worker that announces
    /// itself with this run's configuration, the trials side by side; the
    /// bag is then written from the evaluations' seeds, as the embedded run
    /// writes it. Without it: one simulator with bare names, the bag
    /// recorded from the graph. --simulators 0 starts none and only uses workers
    /// running elsewhere.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(0..=64))]
    pub simulators: Option<u16>,
}

impl TransportArgs {
    /// The transport these flags ask for, for runs of `cfg` (embedded: on
    /// `jobs` threads) recording `record`; a secured graph has its enclaves
    /// checked here, before anything starts.
    pub fn choose(
        &self,
        cfg: &ExperimentConfig,
        jobs: usize,
        quiet: bool,
        record: &RecordMode,
    ) -> Result<Transport, Failure> {
        let external = self.graph.external(cfg.sim.robots.count).map_err(Failure::usage)?;
        let rmw = self.graph.reach.rmw().map_err(Failure::usage)?;
        if rmw == Rmw::Zenoh && self.graph.reach.secure.is_some() {
            return Err(Failure::usage(BadArgument::new(
                "--secure",
                "is DDS Security: a Zenoh graph (--rmw zenoh) cannot be secured with it",
            )));
        }
        if self.graph.reach.rmw == Some(Rmw::Zenoh) && self.transport == TransportKind::Embedded {
            return Err(Failure::usage(BadArgument::new("--rmw", "zenoh: needs --transport ros2")));
        }
        let security = self.graph.security().map_err(Failure::usage)?;
        if security.is_on() && self.transport == TransportKind::Embedded {
            return Err(Failure::usage(BadArgument::new(
                "--secure",
                "secures the ROS 2 graph: needs --transport ros2",
            )));
        }
        Ok(match self.transport {
            TransportKind::Ros2 => {
                let graph = GraphOptions {
                    external,
                    reach: self.graph.reach(),
                    security,
                    lockstep: self.lockstep,
                    patience: self.rejoin.patience(),
                    simulators: self.simulators.map(usize::from),
                    quiet,
                    min_workers: 1,
                    rmw,
                    zenoh: self.graph.reach.zenoh(),
                    zenoh_session: Default::default(),
                };
                graph.check_security(cfg, true, *record != RecordMode::None).map_err(Failure::usage)?;
                Transport::Ros2(graph)
            }
            TransportKind::Embedded if !external.is_empty() => {
                return Err(Failure::usage(BadArgument::new("--external-robots", "needs --transport ros2")));
            }
            TransportKind::Embedded if self.simulators.is_some() => {
                return Err(Failure::usage(BadArgument::new("--simulators", "needs --transport ros2")));
            }
            TransportKind::Embedded => Transport::Embedded { jobs, slice: None },
        })
    }
}

/// `--transport`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TransportKind {
    /// In this process, in parallel (the default).
    Embedded,
    /// The whole ROS 2 graph in this process, evaluations in lockstep over DDS.
    Ros2,
}

/// Where evaluations run.
pub enum Transport {
    /// In this process, `jobs` threads; only the trials of `slice` when given.
    Embedded { jobs: usize, slice: Option<Slice> },
    /// Over a ROS 2 graph started in this process.
    Ros2(GraphOptions),
}

impl Transport {
    /// Whether the run records its bag from the graph as it runs (one simulator
    /// over ROS 2), rather than from the evaluations' seeds afterwards.
    pub fn records_live(&self) -> bool {
        matches!(self, Transport::Ros2(graph) if graph.records_live())
    }
}

/// The config and output folder of a run: from the experiment and the
/// flags, or, with `--resume DIR`, from DIR's checkpoints (then flags that
/// change the config are refused).
pub fn resolve_run(
    experiment: Option<&str>,
    overrides: &kilobot_evolve::Overrides,
    out: Option<&Path>,
    folder: &FolderArgs,
) -> Result<(ExperimentConfig, PathBuf), Failure> {
    let (cfg, out) = match &folder.resume {
        Some(dir) => {
            if experiment.is_some() || out.is_some() {
                let why = "continues the run in DIR with DIR's config: drop the experiment and --out";
                return Err(Failure::usage(BadArgument::new("--resume", why)));
            }
            let cfg = RunFolder::resumed_config(dir).map_err(Failure::usage)?;
            let cfg = cfg.with_overrides(overrides).map_err(Failure::usage)?;
            (cfg, dir.clone())
        }
        None => {
            let experiment = experiment.expect("clap requires the experiment without --resume");
            let cfg = ExperimentConfig::resolve(experiment, overrides).map_err(Failure::usage)?;
            let out = out.map_or_else(|| PathBuf::from("results").join(&cfg.name), Path::to_path_buf);
            (cfg, out)
        }
    };
    check_out(&out)?;
    Ok((cfg, out))
}

pub fn evolve(mut args: EvolveArgs) -> Result<ExitCode, Failure> {
    let signals = StopSignals::install();
    args.run.overrides.settings = std::mem::take(&mut args.settings);
    let (cfg, out) = resolve_run(args.experiment.as_deref(), &args.run.overrides, args.out.as_deref(), &args.folder)?;
    let jobs = args.run.jobs().map_err(Failure::usage)?;
    let mut transport = args.transport.choose(&cfg, jobs, args.run.quiet, &args.record)?;
    let slice = match &args.folder.resume {
        Some(dir) => {
            let held = RunFolder::slice_of(dir).map_err(Failure::usage)?;
            if args.trial_slice.is_some_and(|s| Some(s) != held) {
                let held = held.map_or("the whole run".to_string(), |s| format!("slice {s}"));
                let why =
                    format!("{} holds {held}; --resume continues it as it is (drop --trial-slice)", dir.display());
                return Err(Failure::usage(BadArgument::new("--trial-slice", why)));
            }
            held
        }
        None => args.trial_slice,
    };
    if let Some(s) = slice {
        let Transport::Embedded { slice: ours, .. } = &mut transport else {
            return Err(Failure::usage(BadArgument::new(
                "--trial-slice",
                "runs embedded only (drop --transport ros2)",
            )));
        };
        *ours = Some(s);
    }
    warn_unused_options(&cfg, &args.run.overrides);
    let live = serve_live(&args.live, "kilobots evolve", &cfg)?;
    // Last of the checks, first of the writes: nothing is written before it.
    let folder = RunFolder::open(&out, &cfg, args.folder.mode()).map_err(Failure::usage)?;
    if args.folder.resume.is_none() {
        folder.mark_slice(slice).map_err(Failure::runtime)?;
    }
    let journal = folder.journal(args.folder.checkpoint_every as usize).map_err(Failure::runtime)?;
    // One simulator over ROS 2 records what crosses DDS or Zenoh while it runs;
    // otherwise the bag is written from the evaluations' seeds, each trial
    // as it finishes.
    let bag_failed = |e| Failure::runtime(format!("{}/bag: {e}", out.display()));
    let record = if slice.is_some() { RecordMode::None } else { args.record.clone() };
    let bag = match transport.records_live() {
        true => None,
        false => BagWriter::start(&out, &cfg, &record).map_err(bag_failed)?,
    };
    let watch = match live {
        Some(server) => {
            let watch = Watch::start(server, &cfg, &args.live, args.foxglove_show, signals.cancel());
            let watch = watch.map_err(Failure::runtime)?;
            watch.server().announce();
            Some(watch)
        }
        None => None,
    };
    if let Some(w) = &watch
        && !wait_for_watcher(w.server(), &args.live, Topic::Generation, signals.cancel())
    {
        return Ok(signals.exit_code().unwrap_or(ExitCode::FAILURE));
    }
    let recording = Recording { mode: &record, beside: bag.as_ref(), live: watch.as_ref().map(|w| w as &dyn Progress) };
    let results = run_and_write(&cfg, &transport, recording, args.run.quiet, &out, &journal, signals.cancel())?;
    if let Some(bag) = bag {
        bag.finish(&results).map_err(bag_failed)?;
    }
    if let Some(w) = watch {
        if !signals.cancel().is_cancelled() && !args.run.quiet && args.foxglove_show != Show::Stats {
            eprintln!("Foxglove: playing the evaluation being shown to its end (Ctrl-C to stop)");
        }
        w.finish().map_err(|e| Failure::runtime(e.to_string()))?;
    }
    if let Some(code) = signals.exit_code() {
        eprintln!("stopped; wrote what had run into {} (continue with --resume {})", out.display(), out.display());
        return Ok(code);
    }
    if !args.run.quiet {
        if record != RecordMode::None {
            let size = std::fs::metadata(out.join("bag/bag_0.mcap")).map(|m| m.len()).unwrap_or(0);
            eprintln!("recorded {}/bag ({:.1} MB, --record {})", out.display(), size as f64 / 1e6, args.record);
        }
        summary(&results);
    }
    Ok(ExitCode::SUCCESS)
}

/// Says so when a flag was given that none of the run's settings uses.
pub fn warn_unused_options(cfg: &ExperimentConfig, o: &kilobot_evolve::Overrides) {
    if o.mutation_rate.is_some() && !cfg.settings.iter().any(|s| s.mutation) {
        let settings: Vec<String> = cfg.settings.iter().map(Setting::to_string).collect();
        eprintln!(
            "warning: --mutation-rate is unused: no setting of this run mutates (settings {}; an M setting does)",
            settings.join(",")
        );
    }
}

/// The in-process graph, recording what crosses the graph into `out/bag` as it runs.
fn ros_with_recording(
    cfg: &ExperimentConfig,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
    record: &RecordMode,
    out: &Path,
) -> Result<Vec<TrialResult>, EvolveError> {
    let t = |e: kilobot_ros::RosError| EvolveError::Transport(Box::new(e));
    if !graph.records_live() {
        return run_experiment_in_process_graph(cfg, graph, hooks, None);
    }
    let recording = LiveRecording::start(cfg, graph, record, &out.join("bag")).map_err(t)?;
    let results = run_experiment_in_process_graph(cfg, graph, hooks, recording.as_ref());
    if let Some(r) = recording {
        r.finish().map_err(t)?;
    }
    results
}

/// What a run records: `mode`, and the bag written beside the run, if any
/// (trials go to it as they finish); and who else watches it as it runs
/// (a live view).
#[derive(Clone, Copy)]
pub struct Recording<'a> {
    pub mode: &'a RecordMode,
    pub beside: Option<&'a BagWriter>,
    pub live: Option<&'a dyn Progress>,
}

impl Recording<'_> {
    /// No bag.
    pub const NONE: Recording<'static> = Recording { mode: &RecordMode::None, beside: None, live: None };
}

/// With --foxglove-wait: waits until a client subscribes to `topic`;
/// false if the run was stopped first.
pub fn wait_for_watcher(server: &LiveServer, args: &FoxgloveArgs, topic: Topic, cancel: &Cancel) -> bool {
    if !args.foxglove_wait {
        return true;
    }
    eprintln!("waiting for a Foxglove client to subscribe to {} (Ctrl-C to give up)", topic.name());
    server.wait_for_subscriber(&topic.name(), Duration::from_millis(100), || cancel.is_cancelled())
}

/// The Foxglove server `args` ask for (checked), started before anything
/// is written, so that a port in use fails the run first; None without --foxglove.
pub fn serve_live(args: &FoxgloveArgs, name: &str, cfg: &ExperimentConfig) -> Result<Option<Arc<LiveServer>>, Failure> {
    args.check().map_err(|(flag, why)| Failure::usage(BadArgument::new(flag, why)))?;
    kilobot_live::server::serve(&args.serve, name, cfg).map_err(Failure::runtime)
}

/// Runs every setting and trial of `cfg` and writes the results into `out`.
pub fn run_and_write(
    cfg: &ExperimentConfig,
    transport: &Transport,
    recording: Recording<'_>,
    quiet: bool,
    out: &Path,
    journal: &FileJournal,
    cancel: &Cancel,
) -> Result<Vec<TrialResult>, Failure> {
    let jobs = match transport {
        Transport::Embedded { jobs, .. } => *jobs,
        Transport::Ros2(GraphOptions { simulators: Some(n), .. }) => (*n).max(1),
        Transport::Ros2(_) => 1,
    };
    if !quiet {
        let settings: Vec<String> = cfg.settings.iter().map(Setting::to_string).collect();
        eprintln!(
            "kilobots {}: settings {}, {} trials x {} generations x {} evaluations x {} ticks, {} robots, optimizer {}, {} physics, seed {}, {jobs} jobs -> {}",
            cfg.name,
            settings.join(","),
            cfg.trials,
            cfg.generations,
            cfg.runs_per_generation(),
            cfg.sim.ticks,
            cfg.sim.robots.count,
            cfg.optimizer,
            cfg.sim.physics.backend,
            cfg.seed,
            out.display()
        );
    }
    let work = match transport {
        Transport::Embedded { slice: Some(s), .. } => s.trials(cfg),
        _ => cfg.trial_order(),
    };
    if let Transport::Embedded { slice: Some(s), .. } = transport
        && !quiet
    {
        eprintln!("slice {s}: {} of the run's {} trials", work.len(), cfg.trial_order().len());
    }
    let started = Instant::now();
    let slice = match transport {
        Transport::Embedded { slice, .. } => *slice,
        Transport::Ros2(_) => None,
    };
    let progress = Bars::new(work.len(), cfg.generations, quiet).of_slice(slice);
    let resumed = journal.finished_generations();
    if resumed > 0 && !quiet {
        eprintln!("resuming: {resumed} generations already done in {}/checkpoints", out.display());
    }
    let mut watchers: Vec<&dyn Progress> = vec![&progress];
    watchers.extend(recording.beside.map(|b| b as &dyn Progress));
    watchers.extend(recording.live);
    let watchers = Tee(watchers);
    let hooks = Hooks { progress: &watchers, journal, cancel };
    let results = match transport {
        Transport::Embedded { jobs, .. } => run_trials(cfg, &work, *jobs, hooks),
        Transport::Ros2(graph) => ros_with_recording(cfg, graph, hooks, recording.mode, out),
    }
    .map_err(|e| match e {
        EvolveError::Config(_) => Failure::usage(e),
        other => Failure::runtime(other),
    })?;
    progress.finish();
    journal.sync().map_err(|e| Failure::runtime(format!("syncing the checkpoints in {}: {e}", out.display())))?;
    let secs = started.elapsed().as_secs_f64();
    output::write_all(out, cfg, &results)
        .map_err(|e| Failure::runtime(format!("writing results into {}: {e}", out.display())))?;
    if !quiet {
        let generations = results.iter().map(|r| r.generations.len()).sum::<usize>() - resumed;
        let robot_ticks = generations as f64 * cfg.robot_ticks_per_generation();
        eprintln!(
            "done in {secs:.1} s ({:.2} M robot-ticks/s); wrote {}/config.yaml, generations.csv, populations/, figures/, report.md",
            robot_ticks / secs / 1e6,
            out.display()
        );
    }
    Ok(results)
}
