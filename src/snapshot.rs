//! Arena snapshots of a final-generation evaluation (paper figures 5, 8,
//! 11, 14): the evaluation is run again from its seed, which reproduces it
//! exactly, and the swarm is captured at the configured ticks.

use crate::Evaluator;
use crate::evolve::{EvolveError, TrialResult};
use crate::experiment::{EvaluationMode, ExperimentConfig};
use crate::setting::Setting;
use kilobot_sim_node::{EvaluationSeed, Light, Pose, cluster_labels};

/// The swarm at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub tick: u64,
    pub poses: Vec<Pose>,
    pub lights: Vec<Light>,
    /// Cluster of each robot, 0 the largest.
    pub clusters: Vec<usize>,
}

/// The genomes that ran in the final generation's first evaluation: the
/// population (heterogeneous) or the fittest individual on every robot (clonal).
pub fn final_swarm(cfg: &ExperimentConfig, result: &TrialResult) -> Vec<Vec<f64>> {
    let pop = &result.final_population;
    match cfg.evaluation {
        EvaluationMode::Heterogeneous => pop.iter().map(|i| i.genes.clone()).collect(),
        EvaluationMode::Clonal => {
            let best = pop
                .iter()
                .enumerate()
                .max_by(|(ia, a), (ib, b)| a.fitness.total_cmp(&b.fitness).then(ib.cmp(ia)))
                .map(|(_, i)| i.genes.clone())
                .unwrap_or_default();
            vec![best; pop.len()]
        }
    }
}

/// Re-runs the first evaluation of `result`'s final generation and captures
/// the frames at `cfg.snapshots()`.
pub fn final_generation_frames(cfg: &ExperimentConfig, result: &TrialResult) -> Result<Vec<Frame>, EvolveError> {
    let setting: Setting =
        result.setting.parse().map_err(|m: String| kilobot_sim_node::ConfigError::new("setting", m))?;
    let mut evaluator = Evaluator::new(cfg, &setting)?;
    let index = ((cfg.generations - 1) * cfg.evaluations_per_generation) as u64;
    let ticks = cfg.snapshots();
    let mut frames = Vec::with_capacity(ticks.len());
    let link = cfg.metrics.cluster_link_m;
    evaluator.evaluate_observed(
        &final_swarm(cfg, result),
        EvaluationSeed { trial_seed: result.trial_seed, index },
        |sim| {
            if ticks.contains(&sim.tick()) {
                frames.push(Frame {
                    tick: sim.tick(),
                    poses: sim.poses().to_vec(),
                    lights: sim.lights().to_vec(),
                    clusters: cluster_labels(sim.poses(), link, sim.config().arena.size_m),
                });
            }
        },
    )?;
    Ok(frames)
}
