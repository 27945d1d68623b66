//! The evolution over the ROS 2 graph: the same GA and the same
//! evaluations as the embedded run, with the simulator and the controllers
//! as ROS 2 nodes (in this process or in others).

use crate::RosError;
use crate::client::{GraphClient, Patience, StatsPublisher};
use crate::controller_node::{ControllerHost, Lockstep};
use crate::net::{Reach, context};
use crate::recorder::LiveRecording;
use crate::sim_node::{SimNode, SimNodeOptions};
use kilobot_evolve::evolve::run_trial_with;
use kilobot_evolve::{
    EvaluationBackend, EvolveError, ExperimentConfig, GenerationRecord, Hooks, Individual, Setting, TrialResult,
};
use kilobot_ga::Genome;
use kilobot_msgs::topics::Topic;
use kilobot_sim::{EvaluationMetrics, EvaluationOutcome, EvaluationSeed};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn transport(e: RosError) -> EvolveError {
    EvolveError::Transport(Box::new(e))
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
            self.client.set_luts(&luts, rejoining).map_err(transport)?;
            let r = self.client.evaluate(seed.trial_seed, seed.index, &self.fingerprint).map_err(transport)?;
            if r.success {
                return Ok(EvaluationOutcome {
                    fitness: r.fitness,
                    metrics: EvaluationMetrics {
                        mean_light_distance_m: r.mean_light_distance_m,
                        phototaxis_fraction: r.phototaxis_fraction,
                        clusters: r.clusters as usize,
                        largest_cluster_fraction: r.largest_cluster_fraction,
                    },
                });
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
    /// How the controllers this process starts talk to the simulator.
    pub lockstep: Lockstep,
    pub patience: Patience,
}

/// Runs the trials of one setting against a graph that is already running elsewhere.
pub fn run_setting_on_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let ctx = context(graph.reach).map_err(transport)?;
    let mut client = GraphClient::new(&ctx, &lut_robots(cfg, &graph.external)).map_err(transport)?;
    client.patience = graph.patience;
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

/// Starts a simulator node and a controller host (for all robots but
/// `external`) on threads of this process, each on its own participant.
fn start_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    external: &[usize],
    reach: Reach,
    lockstep: Lockstep,
) -> Result<Nodes, EvolveError> {
    let stop = Arc::new(AtomicBool::new(false));
    let sim = cfg.simulation(setting)?;
    let opts = SimNodeOptions { fingerprint: cfg.fingerprint(setting), ..SimNodeOptions::default() };
    let (s1, s2) = (stop.clone(), stop.clone());
    let sim_thread = std::thread::spawn(move || -> crate::Result<()> {
        let ctx = context(reach)?;
        SimNode::new(&ctx, sim, opts)?.spin(&s1)
    });
    let robots = lut_robots(cfg, external);
    let index = cfg.index(setting);
    let ctl_thread = std::thread::spawn(move || -> crate::Result<()> {
        let ctx = context(reach)?;
        ControllerHost::new(&ctx, &robots, index, lockstep)?.spin(&s2)
    });
    Ok(Nodes { stop, threads: vec![sim_thread, ctl_thread] })
}

/// `kilobots evolve --transport ros2`: for each setting, the whole graph in
/// this process (simulator, controllers, GA), one trial after the other.
pub fn run_experiment_in_process_graph(
    cfg: &ExperimentConfig,
    graph: &GraphOptions,
    hooks: Hooks<'_>,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let mut all = Vec::new();
    for setting in &cfg.settings {
        let nodes = start_graph(cfg, setting, &graph.external, graph.reach, graph.lockstep)?;
        let results = run_setting_on_graph(cfg, setting, graph, hooks, recording);
        nodes.finish()?;
        all.extend(results?);
    }
    Ok(all)
}
