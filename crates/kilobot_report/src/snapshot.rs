//! Arena snapshots of a final-generation evaluation (paper figures 5, 8,
//! 11, 14). An in-process run captures them while the final generation's
//! shown evaluation runs (`TrialResult::snapshots`); where it did not (a
//! run over the ROS 2 graph, a clonal run, one read back from its folder),
//! the evaluation is run again from its seed, which reproduces it exactly.
//! Which evaluation is shown is `kilobot_evolve::generation::shown_evaluation`'s
//! choice, the same as a bag records.

use kilobot_evolve::generation::{capture_frames, shown_evaluation};
use kilobot_evolve::{Evaluator, EvolveError, ExperimentConfig, TrialResult};
pub use kilobot_sim::Frame;

/// The frames at `cfg.snapshots()` of the shown evaluation of `result`'s
/// final generation: those the run captured, or a rerun's.
pub fn final_generation_frames(cfg: &ExperimentConfig, result: &TrialResult) -> Result<Vec<Frame>, EvolveError> {
    if let Some(frames) = &result.snapshots {
        return Ok(frames.clone());
    }
    let mut evaluator = Evaluator::new(cfg, &result.setting)?;
    let shown = shown_evaluation(cfg, &result.final_population, result.trial_seed, cfg.generations - 1);
    Ok(capture_frames(cfg, &mut evaluator, &shown.swarm, shown.seed)?.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_evolve::experiment::EvaluationMode;
    use kilobot_evolve::{Cancel, Hooks, run_trial};

    fn small(evaluation: EvaluationMode) -> ExperimentConfig {
        let mut cfg = ExperimentConfig::load("exp1a").unwrap();
        cfg.generations = 3;
        cfg.sim.robots.count = 12;
        cfg.sim.ticks = 300;
        cfg.snapshot_ticks = vec![0, 120];
        cfg.evaluation = evaluation;
        cfg
    }

    /// The frames a run captures as its final generation runs are the
    /// frames of running that evaluation again, bit for bit.
    #[test]
    fn captured_snapshots_equal_a_rerun_of_the_shown_evaluation() {
        let cfg = small(EvaluationMode::Heterogeneous);
        let cancel = Cancel::new();
        let mut result = run_trial(&cfg, &cfg.settings[0], 0, Hooks::new(&cancel)).unwrap();
        let captured = result.snapshots.take().expect("a heterogeneous run captures its snapshots");
        assert_eq!(captured.iter().map(|f| f.tick).collect::<Vec<_>>(), [0, 120, 300]);
        assert_eq!(captured, final_generation_frames(&cfg, &result).unwrap());
        assert!(captured[2].poses != captured[0].poses, "the swarm must have moved");
    }

    /// A clonal run learns which evaluation is shown only once its
    /// generation is scored: it captures nothing, and the figure reruns it.
    #[test]
    fn a_clonal_run_leaves_the_snapshots_to_a_rerun() {
        let mut cfg = small(EvaluationMode::Clonal);
        cfg.generations = 1;
        let cancel = Cancel::new();
        let result = run_trial(&cfg, &cfg.settings[0], 0, Hooks::new(&cancel)).unwrap();
        assert!(result.snapshots.is_none());
        assert_eq!(final_generation_frames(&cfg, &result).unwrap().len(), 3);
    }
}
