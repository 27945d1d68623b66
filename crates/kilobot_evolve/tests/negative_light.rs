//! negP's light term (`negative_light`, beyond the paper). Under MODEL.md §3's
//! light model the paper's inverse term 1 / max(light_term, 0.01) hardly
//! moves the situation value anywhere in exp1b's arena, so the index (and
//! the fitness) of N settings is all but blind to the light there; the
//! linear term spans the readings. Both choices reach the fitness from a
//! config or the command line, and the blind control does not depend on
//! the choice, so one blind run serves both.

use kilobot_controller::{NegativeLight, Sensors};
use kilobot_evolve::{Cancel, ExperimentConfig, Hooks, Overrides, Setting, generations_csv, run_experiment};
use kilobot_sim::{Pose, light_reading};

fn exp1b(negative_light: NegativeLight) -> ExperimentConfig {
    let o = Overrides { negative_light: Some(negative_light), ..Overrides::default() };
    ExperimentConfig::resolve("exp1b", &o).unwrap()
}

/// The noiseless light term of negP at every point of a 5 mm grid over the
/// arena, for a robot with two neighbours at 50 mm: (smallest, largest).
fn light_term_range(cfg: &ExperimentConfig, setting: &str) -> (f64, f64) {
    let setting: Setting = setting.parse().unwrap();
    let index = cfg.index(&setting);
    let mut lights = Vec::new();
    cfg.sim.scenario.lights_at(0, cfg.sim.ticks, &mut lights);
    let half = cfg.sim.arena.size_m / 2.0 - cfg.sim.robots.radius_m;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let steps = (2.0 * half / 0.005) as usize;
    for ix in 0..=steps {
        for iy in 0..=steps {
            let pose = Pose { x: -half + ix as f64 * 0.005, y: -half + iy as f64 * 0.005, theta: 0.0 };
            let r = light_reading(&pose, &lights, &cfg.sim.light);
            let term = index.value(&Sensors::new(r, &[50.0, 50.0])) - 50.0;
            lo = lo.min(term);
            hi = hi.max(term);
        }
    }
    (lo, hi)
}

#[test]
fn the_inverse_term_moves_p_by_a_fraction_of_a_row_and_the_linear_term_by_several() {
    // Rows are 20 wide under NDM and ODM (p_max = 100 + 100).
    let (lo, hi) = light_term_range(&exp1b(NegativeLight::Inverse), "NDM");
    assert!(lo > 0.01 && hi < 0.06, "inverse N: light term in [{lo}, {hi}]");
    let (lo, hi) = light_term_range(&exp1b(NegativeLight::Inverse), "ODM");
    assert!(lo > 1.0 && hi < 6.0, "inverse O: light term in [{lo}, {hi}]");
    let (lo, hi) = light_term_range(&exp1b(NegativeLight::Linear), "NDM");
    assert!(lo < 30.0 && hi > 80.0, "linear N: light term in [{lo}, {hi}]");
}

/// The generations of a short exp1b run of `setting`, as CSV.
fn short_run(negative_light: NegativeLight, setting: &str) -> String {
    let mut cfg = exp1b(negative_light);
    cfg.settings = vec![setting.parse().unwrap()];
    cfg.trials = 1;
    cfg.generations = 3;
    cfg.sim.ticks = 400;
    let cancel = Cancel::new();
    let results = run_experiment(&cfg, 1, Hooks::new(&cancel)).unwrap();
    generations_csv(&results)
}

#[test]
fn the_choice_changes_the_evolution_of_n_but_not_of_the_blind_control() {
    assert_ne!(short_run(NegativeLight::Inverse, "NDM"), short_run(NegativeLight::Linear, "NDM"));
    assert_eq!(short_run(NegativeLight::Inverse, "BDM"), short_run(NegativeLight::Linear, "BDM"));
}

#[test]
fn a_linear_robot_far_from_the_light_scores_better_than_one_under_it() {
    let cfg = exp1b(NegativeLight::Linear);
    let index = cfg.index(&"NDM".parse().unwrap());
    let neighbours = [40.0, 45.0];
    // p = 42.5 + 25 (row 4) against 42.5 + 80 (row 7)
    assert_eq!(index.row(&Sensors::new(0.25, &neighbours)), 4);
    assert_eq!(index.row(&Sensors::new(0.8, &neighbours)), 7);
}

#[test]
fn a_config_file_names_its_negative_light_and_a_wrong_one_is_refused() {
    let text = ExperimentConfig::load("exp1b").unwrap().to_yaml();
    assert!(text.contains("negative_light: inverse"), "the resolved config must say which term it ran");
    let linear = ExperimentConfig::from_yaml(&text.replace("negative_light: inverse", "negative_light: linear"), "t");
    assert_eq!(linear.unwrap().negative_light, NegativeLight::Linear);
    let err = ExperimentConfig::from_yaml(&text.replace("negative_light: inverse", "negative_light: log"), "t");
    assert!(err.unwrap_err().to_string().contains("negative_light"));
}
