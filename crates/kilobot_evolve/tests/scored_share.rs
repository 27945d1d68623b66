//! `fitness.scored_share` (beyond the paper): the fitness counts only the
//! rows of an evaluation's last ticks, so that it rewards where the swarm
//! is late in the evaluation (after exp2a's light went off, near exp2b's
//! light at its end) rather than over the whole of it. The paper's value,
//! 1, scores every tick. It reaches the fitness from a config file and
//! from `--scored-share`, and a share outside (0, 1] is refused by name.

use kilobot_evolve::{Cancel, ExperimentConfig, Hooks, Overrides, generations_csv, run_experiment};

/// The generations of a short exp2a run (NDM, 1 trial, 3 generations of 400 ticks), as CSV.
fn short_run(scored_share: Option<f64>) -> String {
    let o = Overrides { scored_share, ..Overrides::default() };
    let mut cfg = ExperimentConfig::resolve("exp2a", &o).unwrap();
    cfg.settings = vec!["NDM".parse().unwrap()];
    cfg.trials = 1;
    cfg.generations = 3;
    cfg.sim.ticks = 400;
    let cancel = Cancel::new();
    generations_csv(&run_experiment(&cfg, 1, Hooks::new(&cancel)).unwrap())
}

#[test]
fn the_default_is_every_tick_and_a_share_below_one_changes_the_evolution() {
    let paper = short_run(None);
    assert_eq!(paper, short_run(Some(1.0)), "1 is the paper's fitness, the default");
    assert_ne!(paper, short_run(Some(0.6)), "scoring the last 60% of the ticks must change the fitness");
}

#[test]
fn a_config_file_names_its_scored_share_and_a_wrong_one_is_refused() {
    let text = ExperimentConfig::load("exp2a").unwrap().to_yaml();
    assert!(text.contains("scored_share: 1.0"), "the resolved config must say which ticks it scored");
    let late = ExperimentConfig::from_yaml(&text.replace("scored_share: 1.0", "scored_share: 0.6"), "t");
    assert_eq!(late.unwrap().fitness.scored_share, 0.6);
    for bad in ["0.0", "1.5", "-0.2"] {
        let err = ExperimentConfig::from_yaml(&text.replace("scored_share: 1.0", &format!("scored_share: {bad}")), "t");
        let err = err.unwrap_err().to_string();
        assert!(err.contains("fitness.scored_share"), "{bad}: {err}");
    }
    let o = Overrides { scored_share: Some(0.0), ..Overrides::default() };
    assert!(ExperimentConfig::resolve("exp2a", &o).unwrap_err().to_string().contains("scored_share"));
}
