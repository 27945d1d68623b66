//! The evolution over the ROS 2 graph: the same GA and the same
//! evaluations as the embedded run, with the simulator and the controllers
//! as ROS 2 nodes (in this process or in others).

use crate::evolve::{EvaluationBackend, EvolveError, Progress, TrialResult, run_trial_with};
use crate::experiment::ExperimentConfig;
use crate::setting::Setting;
use ga_node::Genome;
use kilobot_ros::client::{GraphClient, StatsPublisher};
use kilobot_ros::controller_node::ControllerHost;
use kilobot_ros::net::{Reach, context};
use kilobot_ros::sim_node::{SimNode, SimNodeOptions};
use kilobot_sim_node::{EvaluationMetrics, EvaluationOutcome, EvaluationSeed, Simulation};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn transport(e: impl std::fmt::Display) -> EvolveError {
    EvolveError::Transport(e.to_string())
}

/// Evaluations on a running graph: LUTs loaded over `set_lut` (only where
/// they changed), then one `evaluate` call.
pub struct RosBackend {
    client: GraphClient,
    loaded: Vec<Option<Genome>>,
    /// Robots that lost ticks, summed over the run: a non-zero count means
    /// the run is not deterministic and says so.
    pub missed_ticks: u64,
}

impl RosBackend {
    pub fn new(client: GraphClient, robots: usize) -> RosBackend {
        RosBackend { client, loaded: vec![None; robots], missed_ticks: 0 }
    }
}

impl EvaluationBackend for RosBackend {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        for i in self.client.lut_robots() {
            if self.loaded[i].as_ref() != Some(&swarm[i]) {
                self.client.set_lut(i, &swarm[i]).map_err(transport)?;
                self.loaded[i] = Some(swarm[i].clone());
            }
        }
        let r = self.client.evaluate(seed.trial_seed, seed.index).map_err(transport)?;
        let missed: u64 = r.missed_ticks.iter().map(|&m| m as u64).sum();
        if missed > 0 {
            eprintln!("warning: evaluation {} lost {missed} robot-ticks to the lockstep timeout", seed.index);
            self.missed_ticks += missed;
        }
        Ok(EvaluationOutcome {
            fitness: r.fitness,
            metrics: EvaluationMetrics {
                mean_light_distance_m: r.mean_light_distance_m,
                phototaxis_fraction: r.phototaxis_fraction,
                clusters: r.clusters as usize,
                largest_cluster_fraction: r.largest_cluster_fraction,
            },
        })
    }
}

pub fn generation_stats(g: &crate::evolve::GenerationRecord) -> kilobot_msgs::GenerationStats {
    kilobot_msgs::GenerationStats {
        setting: g.setting.clone(),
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

/// The simulation a simulator node runs for `setting` of `cfg`.
pub fn simulation(cfg: &ExperimentConfig, setting: &Setting) -> Result<Simulation, EvolveError> {
    Ok(cfg.simulation(setting)?)
}

/// Robots that get a LUT controller: all but `external`.
pub fn lut_robots(cfg: &ExperimentConfig, external: &[usize]) -> Vec<usize> {
    (0..cfg.sim.robots.count).filter(|i| !external.contains(i)).collect()
}

/// Runs the trials of one setting against a graph that is already running elsewhere.
pub fn run_setting_on_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    external: &[usize],
    reach: Reach,
    progress: &dyn Progress,
) -> Result<Vec<TrialResult>, EvolveError> {
    let ctx = context(reach).map_err(transport)?;
    let client = GraphClient::new(&ctx, &lut_robots(cfg, external)).map_err(transport)?;
    let stats = StatsPublisher::new(&ctx).map_err(transport)?;
    let mut backend = RosBackend::new(client, cfg.sim.robots.count);
    let mut out = Vec::new();
    for trial in 0..cfg.trials {
        let r = run_trial_with(cfg, setting, trial, &mut backend, |g| {
            progress.generation_done(g);
            if let Err(e) = stats.publish(generation_stats(g)) {
                eprintln!("warning: {e}");
            }
        })?;
        progress.trial_done(&r);
        out.push(r);
    }
    Ok(out)
}

/// Stops the node threads when dropped.
struct Nodes {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<Result<(), String>>>,
}

impl Nodes {
    fn finish(mut self) -> Result<(), EvolveError> {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            t.join().map_err(|_| transport("a node thread panicked"))?.map_err(transport)?;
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
) -> Result<Nodes, EvolveError> {
    let stop = Arc::new(AtomicBool::new(false));
    let sim = simulation(cfg, setting)?;
    let (s1, s2) = (stop.clone(), stop.clone());
    let sim_thread = std::thread::spawn(move || -> Result<(), String> {
        let ctx = context(reach).map_err(|e| e.to_string())?;
        let mut node = SimNode::new(&ctx, sim, SimNodeOptions::default()).map_err(|e| e.to_string())?;
        node.spin(&s1).map_err(|e| e.to_string())
    });
    let robots = lut_robots(cfg, external);
    let index = cfg.index(setting);
    let ctl_thread = std::thread::spawn(move || -> Result<(), String> {
        let ctx = context(reach).map_err(|e| e.to_string())?;
        let mut host = ControllerHost::new(&ctx, &robots, index).map_err(|e| e.to_string())?;
        host.spin(&s2).map_err(|e| e.to_string())
    });
    Ok(Nodes { stop, threads: vec![sim_thread, ctl_thread] })
}

/// `kilobots evolve --transport ros2`: for each setting, the whole graph in
/// this process (simulator, controllers, GA), one trial after the other.
pub fn run_experiment_in_process_graph(
    cfg: &ExperimentConfig,
    external: &[usize],
    reach: Reach,
    progress: &dyn Progress,
) -> Result<Vec<TrialResult>, EvolveError> {
    let mut all = Vec::new();
    for setting in cfg.parsed_settings() {
        let nodes = start_graph(cfg, &setting, external, reach)?;
        let results = run_setting_on_graph(cfg, &setting, external, reach, progress);
        nodes.finish()?;
        all.extend(results?);
    }
    Ok(all)
}
