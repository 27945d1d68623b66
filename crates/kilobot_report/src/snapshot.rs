//! Arena snapshots of a final-generation evaluation (paper figures 5, 8,
//! 11, 14): the evaluation is run again from its seed, which reproduces it
//! exactly, and the swarm is captured at the configured ticks. Which
//! evaluation is shown is `kilobot_evolve::generation::shown_evaluation`'s
//! choice, the same as a bag records.

use kilobot_evolve::generation::shown_evaluation;
use kilobot_evolve::{Evaluator, EvolveError, ExperimentConfig, TrialResult};
use kilobot_sim::{Light, Pose, Simulation, cluster_labels};

/// The swarm at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub tick: u64,
    pub poses: Vec<Pose>,
    pub lights: Vec<Light>,
    /// Cluster of each robot, 0 the largest.
    pub clusters: Vec<usize>,
}

impl Frame {
    /// The swarm as `sim` holds it now, clusters linked within `link_m`.
    pub fn of(sim: &Simulation, link_m: f64) -> Frame {
        Frame {
            tick: sim.tick(),
            poses: sim.poses().to_vec(),
            lights: sim.lights().to_vec(),
            clusters: cluster_labels(sim.poses(), link_m, sim.config().arena.size_m),
        }
    }
}

/// Re-runs the shown evaluation of `result`'s final generation and captures
/// the frames at `cfg.snapshots()`.
pub fn final_generation_frames(cfg: &ExperimentConfig, result: &TrialResult) -> Result<Vec<Frame>, EvolveError> {
    let mut evaluator = Evaluator::new(cfg, &result.setting)?;
    let shown = shown_evaluation(cfg, &result.final_population, result.trial_seed, cfg.generations - 1);
    let ticks = cfg.snapshots();
    let mut frames = Vec::with_capacity(ticks.len());
    let link = cfg.metrics.cluster_link_m;
    evaluator.evaluate_observed(&shown.swarm, shown.seed, |sim| {
        if ticks.contains(&sim.tick()) {
            frames.push(Frame::of(sim, link));
        }
    })?;
    Ok(frames)
}
