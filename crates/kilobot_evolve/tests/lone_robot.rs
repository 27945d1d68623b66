//! MODEL.md §5's `alone` choice reaches the fitness: a robot that never hears a
//! neighbour scores as the worst case under the sum aggregate by default
//! (`alone: worst`, rows 9-10), and as `alone: range` scores it
//! under `alone: range` (rows 3-4), from a preset or the command line.

use kilobot_controller::{Alone, GENOME_LEN, Lut, LutController};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting};
use kilobot_sim::{EvaluationSeed, local_performance};

/// Fitness per tick of a one-robot swarm under setting N (sum of distances).
fn lone_fitness_per_tick(overrides: &Overrides) -> (Alone, f64) {
    let mut cfg = ExperimentConfig::resolve("exp1a", overrides).unwrap();
    cfg.sim.robots.count = 1;
    cfg.sim.ticks = 300;
    let setting: Setting = "N".parse().unwrap();
    let index = cfg.index(&setting);
    let mut sim = cfg.simulation(&setting).unwrap();
    sim.reset(EvaluationSeed { trial_seed: 3, index: 0 }).unwrap();
    let lut = Lut::from_genes(&[0.5; GENOME_LEN]).unwrap();
    let outcome = sim.run(&mut [LutController::new(lut, index)]);
    (index.alone, outcome.fitness[0] / cfg.sim.ticks as f64)
}

#[test]
fn a_lone_robot_scores_the_worst_rows_by_default_and_the_range_rows_when_asked() {
    let fitness = ExperimentConfig::load("exp1a").unwrap().fitness;
    let p = |row| local_performance(row, &fitness);

    let (alone, per_tick) = lone_fitness_per_tick(&Overrides::default());
    assert_eq!(alone, Alone::Worst);
    // p = 400 + 100 (1 - r) over p_max = 500: rows 9 and 10 only.
    assert!(per_tick >= p(10) && per_tick <= p(9), "{per_tick} per tick, not within P(10)..P(9)");

    let range = Overrides { alone: Some(Alone::Range), ..Overrides::default() };
    let (alone, per_tick) = lone_fitness_per_tick(&range);
    assert_eq!(alone, Alone::Range);
    // p = 100 + 100 (1 - r) over 500: rows 3 and 4 only.
    assert!(per_tick >= p(4) && per_tick <= p(3), "{per_tick} per tick, not within P(4)..P(3)");
}

#[test]
fn a_config_file_names_its_alone_choice_and_a_wrong_one_is_refused() {
    let text = ExperimentConfig::load("exp1a").unwrap().to_yaml();
    assert!(text.contains("alone: worst"), "the resolved config must say which reading it ran");
    let range = ExperimentConfig::from_yaml(&text.replace("alone: worst", "alone: range"), "test").unwrap();
    assert_eq!(range.alone, Alone::Range);
    let err = ExperimentConfig::from_yaml(&text.replace("alone: worst", "alone: never"), "test").unwrap_err();
    assert!(err.to_string().contains("alone"), "{err}");
}
