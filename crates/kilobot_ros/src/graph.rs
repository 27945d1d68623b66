//! The evolution over the ROS 2 graph: the same GA and the same
//! evaluations as the embedded run, with the simulator and the controllers
//! as ROS 2 nodes (in this process or in others).

use crate::RosError;
use crate::affinity::PinnedForWorker;
use crate::client::{GraphClient, Patience, StatsPublisher, outcome_of};
use crate::controller_node::{ControllerHost, Lockstep};
use crate::dispatch::{DispatchOptions, Dispatcher};
use crate::net::{Reach, ZenohOptions, secure_context};
use crate::recorder::LiveRecording;
use crate::rmw::{self, Rmw};
use crate::security::permissions::{CONTROLLERS_ENCLAVE, GA_ENCLAVE, RECORDER_ENCLAVE, Robots, SIM_ENCLAVE};
use crate::security::{Role, Security};
use crate::sim_node::{SimNode, SimNodeOptions};
use kilobot_evolve::evolve::{run_trial_scored, run_trial_with};
use kilobot_evolve::generation::score_generation_over;
use kilobot_evolve::{
    EvaluationBackend, EvolveError, ExperimentConfig, GenerationRecord, Hooks, Individual, Setting, TrialResult,
};
use kilobot_ga::Genome;
use kilobot_msgs::topics::{Namespace, Topic};
use kilobot_sim::{EvaluationOutcome, EvaluationSeed};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

fn transport(e: RosError) -> EvolveError {
    match e {
        RosError::Stopped => EvolveError::Cancelled,
        e => EvolveError::Transport(Box::new(e)),
    }
}

/// Evaluations on a running graph: every LUT loaded over `set_lut`, then
/// one `evaluate` call. An evaluation that ended because controllers fell
/// silent (died, restarted without their LUTs) is repeated once their LUTs
/// are loaded again, so no fitness is ever scored with a LUT a controller
/// did not have; one that keeps failing ends the run with the robots named.
pub struct RosBackend {
    client: GraphClient,
    fingerprint: String,
    /// Evaluations repeated because controllers fell silent.
    pub repeated: u64,
}

/// How often one evaluation is repeated after controllers fell silent
/// before the run gives up on them.
pub const MAX_REPEATS: u32 = 5;

impl RosBackend {
    pub fn new(client: GraphClient, fingerprint: String) -> RosBackend {
        RosBackend { client, fingerprint, repeated: 0 }
    }
}

impl EvaluationBackend for RosBackend {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        let robots = self.client.lut_robots();
        let mut rejoining = false;
        for attempt in 0.. {
            let luts: Vec<(usize, &[f64])> = robots.iter().map(|&i| (i, &swarm[i][..])).collect();
            let r = self.client.load_and_evaluate(&luts, rejoining, seed, &self.fingerprint).map_err(transport)?;
            if r.success {
                return Ok(outcome_of(&r));
            }
            if r.silent_robots.is_empty() || attempt >= MAX_REPEATS {
                return Err(transport(RosError::Protocol(format!("evaluation {}: {}", seed.index, r.message))));
            }
            eprintln!(
                "warning: evaluation {}: {}; loading their LUTs again and repeating the evaluation",
                seed.index, r.message
            );
            self.repeated += 1;
            rejoining = true;
        }
        unreachable!("the loop returns")
    }
}

/// One generation's record as a /ga/generation message.
pub fn generation_stats(g: &GenerationRecord) -> kilobot_msgs::GenerationStats {
    kilobot_msgs::GenerationStats {
        setting: g.setting.to_string(),
        trial: g.trial as u32,
        generation: g.generation as u32,
        group_performance: g.group_performance,
        best_fitness: g.best_fitness,
        mean_fitness: g.mean_fitness,
        mean_left: g.mean_left,
        mean_right: g.mean_right,
        mean_light_distance_m: g.metrics.mean_light_distance_m,
        phototaxis_fraction: g.metrics.phototaxis_fraction,
        clusters: g.metrics.clusters,
        largest_cluster_fraction: g.metrics.largest_cluster_fraction,
    }
}

/// One generation's LUTs and fitness as a /ga/population message.
pub fn population_msg(
    setting: Setting,
    trial: usize,
    generation: usize,
    pop: &[Individual],
) -> kilobot_msgs::Population {
    kilobot_msgs::Population {
        setting: setting.to_string(),
        trial: trial as u32,
        generation: generation as u32,
        genome_len: pop.first().map_or(0, |i| i.genes.len()) as u32,
        genes: pop.iter().flat_map(|i| i.genes.iter().copied()).collect(),
        fitness: pop.iter().map(|i| i.fitness).collect(),
    }
}

/// Robots that get a LUT controller: all but `external`.
pub fn lut_robots(cfg: &ExperimentConfig, external: &[usize]) -> Vec<usize> {
    (0..cfg.sim.robots.count).filter(|i| !external.contains(i)).collect()
}

/// How a run uses the graph.
#[derive(Clone, Debug)]
pub struct GraphOptions {
    /// Robots driven by a controller that is not ours (no `set_lut`).
    pub external: Vec<usize>,
    pub reach: Reach,
    /// Plain DDS, or each participant secured with its enclave.
    pub security: Security,
    /// How the controllers this process starts talk to the simulator.
    pub lockstep: Lockstep,
    pub patience: Patience,
    /// `None`: one simulator with bare names, trials one after the other,
    /// the bag recorded from the graph (DDS or Zenoh). `Some(n)`: evaluations dispatched over
    /// simulator workers ([`crate::dispatch`]), trials side by side, the bag
    /// written from the seeds; a run that starts its own graph starts `n`
    /// of them (`/sim_0` ...), ga_node none.
    pub simulators: Option<usize>,
    /// No status lines from the dispatcher.
    pub quiet: bool,
    /// With workers: how many to wait for before the first evaluation (at
    /// most the first-contact patience); a graph this process starts waits for all of its own.
    pub min_workers: usize,
    /// The middleware every participant of the run speaks.
    pub rmw: Rmw,
    /// With [`Rmw::Zenoh`]: the router the participants connect to.
    pub zenoh: ZenohOptions,
    /// With [`Rmw::Zenoh`]: the one session the participants of this
    /// process share, opened by the first.
    pub zenoh_session: SharedZenohSession,
}

/// The Zenoh session every participant of one process's graph shares, as
/// rmw_zenoh opens one session per context: the nodes in this process then
/// reach each other inside it (no socket, no router between them) and
/// everyone else through its router. Empty until the first participant;
/// clones share it.
#[derive(Clone, Default)]
pub struct SharedZenohSession(Arc<Mutex<Option<rmw::Context>>>);

impl std::fmt::Debug for SharedZenohSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let open = self.0.lock().map(|s| s.is_some()).unwrap_or(false);
        f.debug_struct("SharedZenohSession").field("open", &open).finish()
    }
}

impl GraphOptions {
    /// Whether the bag is recorded from the graph as the run goes (one
    /// simulator), rather than written from the evaluations' seeds
    /// afterwards (workers).
    pub fn records_live(&self) -> bool {
        self.simulators.is_none()
    }

    /// The live recorder's participant: over DDS secured with the
    /// recorder's enclave (/kilobots/recorder) when the run is secured.
    pub fn recorder_participant(&self) -> crate::Result<rmw::Context> {
        if self.rmw == Rmw::Zenoh {
            return zenoh_participant(self);
        }
        let enclave = self.security.enclave_for(RECORDER_ENCLAVE, &Role::Recorder, "", &Robots::All)?;
        Ok(secure_context(self.reach, enclave.as_ref())?.into())
    }

    /// A participant for a node in `role` (default enclave `enclave`) in
    /// simulator namespace `ns`: secured with its enclave, its
    /// permissions checked first, when the run is secured.
    pub fn participant(
        &self,
        cfg: &ExperimentConfig,
        enclave: &str,
        role: &Role,
        ns: &Namespace,
    ) -> crate::Result<rmw::Context> {
        if self.rmw == Rmw::Zenoh {
            return zenoh_participant(self);
        }
        let robots = Robots::Only((0..cfg.sim.robots.count).collect());
        let enclave = self.security.enclave_for(enclave, role, ns.as_str(), &robots)?;
        Ok(secure_context(self.reach, enclave.as_ref())?.into())
    }

    /// The GA's participant.
    fn ga_participant(&self, cfg: &ExperimentConfig) -> crate::Result<rmw::Context> {
        self.participant(cfg, GA_ENCLAVE, &Role::Ga, &Namespace::default())
    }

    /// Checks, before any participant starts, every enclave a run of `cfg`
    /// in this process uses: the GA's, the recorder's when it records from
    /// DDS (`records`), and when it starts its own graph (`with_nodes`) the
    /// simulator's and the controllers'.
    pub fn check_security(&self, cfg: &ExperimentConfig, with_nodes: bool, records: bool) -> crate::Result<()> {
        let robots = Robots::Only((0..cfg.sim.robots.count).collect());
        let ns = "";
        self.security.enclave_for(GA_ENCLAVE, &Role::Ga, ns, &robots)?;
        if records && self.records_live() {
            self.security.enclave_for(RECORDER_ENCLAVE, &Role::Recorder, ns, &Robots::All)?;
        }
        if with_nodes {
            self.security.enclave_for(SIM_ENCLAVE, &Role::Sim, ns, &robots)?;
            let own = Role::Controllers(Robots::Only(lut_robots(cfg, &self.external)));
            self.security.enclave_for(CONTROLLERS_ENCLAVE, &own, ns, &robots)?;
        }
        Ok(())
    }
}

/// A participant of a Zenoh graph: connected to `graph.zenoh`'s router;
/// DDS Security has no Zenoh counterpart here, so a secured run is refused.
#[cfg(feature = "zenoh")]
fn zenoh_participant(graph: &GraphOptions) -> crate::Result<rmw::Context> {
    if graph.security.is_on() {
        return Err(RosError::Environment(
            "--secure is DDS Security: a Zenoh graph (--rmw zenoh) cannot be secured with it".into(),
        ));
    }
    let mut shared = graph.zenoh_session.0.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(ctx) = shared.as_ref() {
        return Ok(ctx.clone());
    }
    let ctx: rmw::Context = crate::net::zenoh_context(&graph.zenoh)?.into();
    *shared = Some(ctx.clone());
    Ok(ctx)
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_participant(_: &GraphOptions) -> crate::Result<rmw::Context> {
    Err(crate::net::no_zenoh())
}

/// The Zenoh router this process serves (`--zenoh-router`, over Zenoh), if any.
pub fn serve_zenoh_router(graph: &GraphOptions) -> crate::Result<crate::net::ZenohRouter> {
    match graph.rmw {
        Rmw::Zenoh => crate::net::serve_zenoh_router(&graph.zenoh),
        Rmw::Dds => Ok(Default::default()),
    }
}

/// Runs the trials of one setting against a graph that is already running elsewhere.
pub fn run_setting_on_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let ctx = graph.ga_participant(cfg).map_err(transport)?;
    let mut client = GraphClient::new(&ctx, &lut_robots(cfg, &graph.external)).map_err(transport)?;
    client.patience = graph.patience;
    client.leave_external(&Namespace::default(), &graph.external);
    client.stop_on(hooks.cancel);
    let stats = StatsPublisher::new(&ctx).map_err(transport)?;
    let mut backend = RosBackend::new(client, cfg.fingerprint(setting));
    let mut out = Vec::new();
    for trial in 0..cfg.trials {
        if let Some(rec) = recording {
            rec.before_generation(0, cfg.generations).map_err(transport)?;
        }
        let r = run_trial_with(cfg, setting, trial, &mut backend, hooks, |g| {
            if let Err(e) = stats.publish(generation_stats(g)) {
                eprintln!("warning: {e}");
            }
            if let Some(rec) = recording
                && let Err(e) = rec.write_direct(Topic::Generation, &generation_stats(g))
            {
                eprintln!("warning: recording: {e}");
            }
            if let Some(rec) = recording
                && let Err(e) = rec.before_generation(g.generation + 1, cfg.generations)
            {
                eprintln!("warning: recording: {e}");
            }
        })?;
        if r.generations.is_empty() {
            break; // interrupted before this trial began
        }
        for (g, pop) in r.history.iter().enumerate() {
            let msg = population_msg(r.setting, r.trial, g, pop);
            if let Some(rec) = recording
                && let Err(e) = rec.write_direct(Topic::Population, &msg)
            {
                eprintln!("warning: recording: {e}");
            }
            if let Err(e) = stats.publish_population(msg) {
                eprintln!("warning: {e}");
            }
        }
        let complete = r.generations.len() == cfg.generations;
        if complete {
            hooks.progress.trial_done(&r);
        }
        out.push(r);
        if !complete {
            break; // stopped in this trial
        }
    }
    Ok(out)
}

/// Runs the trials of one setting side by side, their evaluations
/// dispatched over the simulator workers that announce themselves with this
/// setting's fingerprint ([`crate::dispatch`]); the results come back in
/// trial order, the same as the embedded run's.
pub fn run_setting_on_workers(
    cfg: &ExperimentConfig,
    setting: &Setting,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let ctx = graph.ga_participant(cfg).map_err(transport)?;
    let opts = DispatchOptions {
        fingerprint: cfg.fingerprint(setting),
        lut_robots: lut_robots(cfg, &graph.external),
        external: graph.external.clone(),
        patience: graph.patience,
        quiet: graph.quiet,
        min_workers: graph.min_workers,
    };
    let dispatcher = Dispatcher::start(&ctx, opts).map_err(transport)?;
    let stats = std::sync::Mutex::new(StatsPublisher::new(&ctx).map_err(transport)?);
    let publish = |what: Result<(), RosError>| {
        if let Err(e) = what {
            eprintln!("warning: {e}");
        }
    };
    let trials: Vec<Result<TrialResult, EvolveError>> = std::thread::scope(|scope| {
        let running: Vec<_> = (0..cfg.trials)
            .map(|trial| {
                let (dispatcher, stats) = (&dispatcher, &stats);
                scope.spawn(move || {
                    let r = run_trial_scored(
                        cfg,
                        setting,
                        trial,
                        hooks,
                        |g| publish(stats.lock().map_or(Ok(()), |s| s.publish(generation_stats(g)))),
                        |pop, seed, g| {
                            score_generation_over(cfg, pop, seed, g, |work| dispatcher.evaluate_all(work, hooks.cancel))
                        },
                    );
                    // One failed trial fails the run: the others stop at their next evaluation.
                    if let Err(e) = &r {
                        dispatcher.abort(&format!("setting {setting} trial {trial}: {e}"));
                    }
                    r
                })
            })
            .collect();
        running
            .into_iter()
            .map(|t| t.join().unwrap_or_else(|_| Err(transport(RosError::Protocol("a trial thread panicked".into())))))
            .collect()
    });
    if !graph.quiet {
        let by: Vec<String> = dispatcher.done_by_worker().iter().map(|(ns, n)| format!("{ns} {n}")).collect();
        eprintln!("kilobot_ga: setting {setting}: evaluations per worker: {}", by.join(", "));
    }
    let mut out = Vec::new();
    for r in trials {
        let r = r?;
        if r.generations.is_empty() {
            continue; // interrupted before this trial began
        }
        for (g, pop) in r.history.iter().enumerate() {
            let msg = population_msg(r.setting, r.trial, g, pop);
            publish(stats.lock().map_or(Ok(()), |s| s.publish_population(msg)));
        }
        if r.generations.len() == cfg.generations {
            hooks.progress.trial_done(&r);
        }
        out.push(r);
    }
    Ok(out)
}

/// Stops the node threads when dropped.
struct Nodes {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<crate::Result<()>>>,
}

impl Nodes {
    fn finish(mut self) -> Result<(), EvolveError> {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            t.join().map_err(|_| transport(RosError::Protocol("a node thread panicked".into())))?.map_err(transport)?;
        }
        Ok(())
    }
}

impl Drop for Nodes {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// The namespace of worker `k` of a graph this process starts: `/sim_<k>`.
pub fn worker_namespace(k: usize) -> Namespace {
    Namespace::parse(&format!("sim_{k}")).expect("sim_<k> is a valid namespace")
}

/// Starts, on threads of this process and each on its own participant, a
/// simulator node and a controller host (for all robots but `external`)
/// per namespace of `workers`.
fn start_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    graph: &GraphOptions,
    workers: &[Namespace],
) -> Result<Nodes, EvolveError> {
    let stop = Arc::new(AtomicBool::new(false));
    let lockstep = graph.lockstep;
    let mut threads = Vec::new();
    let start = PinnedForWorker::start();
    for (k, ns) in workers.iter().enumerate() {
        // The swarm path's worker on one CPU, its participants' threads and
        // its node threads alike (crate::affinity says why); the per-robot
        // path is bound by its CPU time, not by hand-offs, and spreads.
        let _pinned = match lockstep {
            Lockstep::Swarm => PinnedForWorker::new(k, start),
            Lockstep::PerRobot => None,
        };
        let sim = cfg.simulation(setting)?;
        let opts = SimNodeOptions::for_setting(cfg, setting, ns.clone());
        let (s1, s2) = (stop.clone(), stop.clone());
        // Participants one after the other: rustdds participants created at
        // the same instant sometimes never discover each other
        // (ARCHITECTURE.md, "Decisions": starting participants).
        let ctx = graph.participant(cfg, SIM_ENCLAVE, &Role::Sim, ns).map_err(transport)?;
        threads.push(std::thread::spawn(move || -> crate::Result<()> { SimNode::new(&ctx, sim, opts)?.spin(&s1) }));
        let robots = lut_robots(cfg, &graph.external);
        let index = cfg.index(setting);
        let own = Role::Controllers(Robots::Only(robots.clone()));
        let ctx = graph.participant(cfg, CONTROLLERS_ENCLAVE, &own, ns).map_err(transport)?;
        let ns = ns.clone();
        threads.push(std::thread::spawn(move || -> crate::Result<()> {
            ControllerHost::new(&ctx, &ns, &robots, index, lockstep)?.spin(&s2)
        }));
    }
    Ok(Nodes { stop, threads })
}

/// `kilobots evolve --transport ros2`: for each setting, the whole graph in
/// this process (simulator, controllers, GA): one simulator and one trial
/// after the other, or (`graph.simulators`) that many workers and the
/// trials side by side.
pub fn run_experiment_in_process_graph(
    cfg: &ExperimentConfig,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    // Over Zenoh with --zenoh-router: the router the whole graph meets at, in this process.
    let _router = serve_zenoh_router(graph).map_err(transport)?;
    let mut all = Vec::new();
    for setting in &cfg.settings {
        let (workers, results) = match graph.simulators {
            None => {
                let nodes = start_graph(cfg, setting, graph, &[Namespace::default()])?;
                (nodes, run_setting_on_graph(cfg, setting, graph, hooks, recording))
            }
            Some(n) => {
                let names: Vec<Namespace> = (0..n).map(worker_namespace).collect();
                let nodes = start_graph(cfg, setting, graph, &names)?;
                let graph = GraphOptions { min_workers: graph.min_workers.max(n), ..graph.clone() };
                (nodes, run_setting_on_workers(cfg, setting, &graph, hooks))
            }
        };
        workers.finish()?;
        all.extend(results?);
        if hooks.cancel.is_cancelled() {
            break;
        }
    }
    Ok(all)
}
