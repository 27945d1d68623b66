//! The GA, as the paper specifies it, raises group performance on a small
//! exp1a run, by a margin that selection-free evolution does not reach.
//!
//! Both runs below are seeded, so the test is deterministic; the margin is
//! there so that it does not pass by luck of the chosen seed. The control
//! breeds with the same operators but tells the GA a constant fitness, so
//! parents are picked at random: whatever it "gains" is drift.
//!
//! A generation's group performance depends heavily on its random placement,
//! so the gain is measured by re-evaluating the first and the last population
//! on the same fresh placements and noise (common random numbers).

use kilobot_evolve::trial_seed;
use kilobot_evolve::{Evaluator, ExperimentConfig, Overrides, Setting, SimOverrides, run_trial};
use kilobot_ga::Ga;
use kilobot_sim::{EvaluationSeed, Stream, stream_seed};

const TRIALS: usize = 12;
const GENERATIONS: usize = 100;

fn small() -> ExperimentConfig {
    let o = Overrides {
        sim: SimOverrides { ticks: Some(1000), ..Default::default() },
        generations: Some(GENERATIONS),
        seed: Some(11),
        ..Overrides::default()
    };
    ExperimentConfig::load("exp1a").unwrap().with_overrides(&o).unwrap()
}

/// Placements on which first and last populations are compared: none of them
/// is an evaluation seed used during evolution.
const REEVALUATIONS: u64 = 4;

/// Mean group performance of `population` over the re-evaluation placements.
fn reevaluate(cfg: &ExperimentConfig, setting: &Setting, population: &[Vec<f64>]) -> f64 {
    let mut evaluator = Evaluator::new(cfg, setting).unwrap();
    let total: f64 = (0..REEVALUATIONS)
        .map(|k| {
            evaluator.evaluate(population, EvaluationSeed { trial_seed: 999, index: k }).unwrap().group_performance()
        })
        .sum();
    total / REEVALUATIONS as f64
}

fn first_population(cfg: &ExperimentConfig, setting: &Setting, trial: usize) -> Ga {
    let seed = trial_seed(cfg.seed, trial);
    Ga::new(cfg.ga_params(setting.mutation), stream_seed(seed, Stream::Ga, 0)).unwrap()
}

/// The last population of a run whose GA is told a constant fitness.
fn without_selection(cfg: &ExperimentConfig, setting: &Setting, trial: usize) -> Vec<Vec<f64>> {
    let mut ga = first_population(cfg, setting, trial);
    for _ in 1..cfg.generations {
        ga.tell(&vec![1.0; ga.ask().len()]).unwrap();
    }
    ga.ask().to_vec()
}

#[test]
fn selection_raises_group_performance_beyond_what_random_breeding_gives() {
    let cfg = small();
    let setting: Setting = "N".parse().unwrap();
    let (mut evolved, mut control) = (vec![], vec![]);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..TRIALS)
            .map(|t| {
                let cfg = &cfg;
                s.spawn(move || {
                    let first = reevaluate(cfg, &setting, first_population(cfg, &setting, t).ask());
                    let r = run_trial(cfg, &setting, t, kilobot_evolve::Hooks::new(&kilobot_evolve::Cancel::new()))
                        .unwrap();
                    let last: Vec<Vec<f64>> = r.final_population.into_iter().map(|i| i.genes).collect();
                    let evolved = reevaluate(cfg, &setting, &last);
                    let drifted = reevaluate(cfg, &setting, &without_selection(cfg, &setting, t));
                    (evolved / first, drifted / first)
                })
            })
            .collect();
        for h in handles {
            let (e, c) = h.join().unwrap();
            evolved.push(e);
            control.push(c);
        }
    });
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "gain with selection {evolved:?} (mean {:.3}); without {control:?} (mean {:.3})",
        mean(&evolved),
        mean(&control)
    );
    assert!(mean(&evolved) > 1.04, "selection gained only {:.3}", mean(&evolved));
    // Paired by trial (same first population, same re-evaluation placements):
    // the mean difference must exceed 2.5 standard errors, which a selection
    // that does nothing reaches with probability below 2% (one-sided t, 11
    // degrees of freedom). The paper's GA is a weak optimiser (MODEL.md §10): at
    // this size it measured 2.9 standard errors.
    let diff: Vec<f64> = evolved.iter().zip(&control).map(|(e, c)| e - c).collect();
    let m = mean(&diff);
    let se = (diff.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (diff.len() - 1) as f64 / diff.len() as f64).sqrt();
    eprintln!("paired difference {m:.3}, standard error {se:.3}");
    assert!(m > 2.5 * se, "selection beats random breeding by {m:.3}, under 2.5 standard errors ({se:.3})");
}
