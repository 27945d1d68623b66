//! `fitness.max_k` (MODEL.md §6) multiplies every local performance, so every
//! fitness, by one constant; the paper's GA (tournaments and elitism) and the
//! other optimisers (ranks) use only the order of the fitness, so a run
//! with any max_k evolves the same populations and behaviour: only the
//! fitness columns scale. The sensitivity study relies on this instead of
//! running a max_k variant.

use kilobot_evolve::{Cancel, ExperimentConfig, GenerationRecord, Hooks, Overrides, SimOverrides, run_experiment};

fn records(max_k: f64, optimizer: &str) -> Vec<GenerationRecord> {
    let o = Overrides {
        settings: vec!["N".parse().unwrap(), "ODM".parse().unwrap()],
        trials: Some(2),
        generations: Some(6),
        sim: SimOverrides { ticks: Some(300), robots: Some(20), ..SimOverrides::default() },
        seed: Some(5),
        max_k: Some(max_k),
        optimizer: Some(optimizer.parse().unwrap()),
        ..Overrides::default()
    };
    let cfg = ExperimentConfig::load("exp1a").unwrap().with_overrides(&o).unwrap();
    run_experiment(&cfg, 2, Hooks::new(&Cancel::new())).unwrap().into_iter().flat_map(|t| t.generations).collect()
}

#[test]
fn max_k_scales_the_fitness_and_changes_nothing_else() {
    for optimizer in ["ga", "cmaes"] {
        let (paper, one) = (records(20.0, optimizer), records(1.0, optimizer));
        assert_eq!(paper.len(), one.len());
        for (a, b) in paper.iter().zip(&one) {
            let at = format!("{optimizer}, {} trial {} generation {}", a.setting, a.trial, a.generation);
            assert_eq!((a.mean_left, a.mean_right), (b.mean_left, b.mean_right), "{at}: the populations differ");
            assert_eq!(a.metrics, b.metrics, "{at}: the behaviour differs");
            for (x, y) in [(a.group_performance, b.group_performance), (a.best_fitness, b.best_fitness)] {
                assert!((x - 20.0 * y).abs() <= 1e-9 * x.abs(), "{at}: {x} is not 20 x {y}");
            }
        }
    }
}
