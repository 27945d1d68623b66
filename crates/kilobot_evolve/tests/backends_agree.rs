//! The kinematic and the rapier2d backends agree on behaviour: the hand-made
//! phototaxis LUT of MODEL.md §10 and random LUTs give, under both, the same
//! phototaxis share and largest-cluster share within a stated tolerance,
//! averaged over several seeds. They need not agree tick by tick.

use kilobot_controller::GENOME_LEN;
use kilobot_evolve::Evaluator;
use kilobot_evolve::ExperimentConfig;
use kilobot_sim::{EvaluationMetrics, EvaluationSeed, PhysicsBackend};
use rand::{Rng, SeedableRng};

const SEEDS: u64 = 6;
/// Largest allowed difference of the seed-averaged shares between backends.
const TOLERANCE: f64 = 0.08;

/// One exp1a evaluation in setting ND, robot i running `luts[i]`.
fn run(backend: PhysicsBackend, luts: &[Vec<f64>], seed: u64) -> EvaluationMetrics {
    let mut cfg = ExperimentConfig::load("exp1a").unwrap();
    cfg.sim.physics.backend = backend;
    let mut evaluator = Evaluator::new(&cfg, &"ND".parse().unwrap()).unwrap();
    evaluator.evaluate(luts, EvaluationSeed { trial_seed: seed, index: 0 }).unwrap().metrics
}

/// Seed-averaged (phototaxis share, largest cluster share).
fn averaged(backend: PhysicsBackend, luts_for: &dyn Fn(u64) -> Vec<Vec<f64>>) -> (f64, f64) {
    let (mut photo, mut cluster) = (0.0, 0.0);
    for seed in 1..=SEEDS {
        let m = run(backend, &luts_for(seed), seed);
        photo += m.phototaxis_fraction;
        cluster += m.largest_cluster_fraction;
    }
    (photo / SEEDS as f64, cluster / SEEDS as f64)
}

fn compare(name: &str, luts_for: &dyn Fn(u64) -> Vec<Vec<f64>>) {
    let rapier = averaged(PhysicsBackend::Rapier2d, luts_for);
    let kinematic = averaged(PhysicsBackend::Kinematic, luts_for);
    eprintln!("{name}: rapier2d (phototaxis, largest cluster) = {rapier:?}, kinematic = {kinematic:?}");
    assert!((rapier.0 - kinematic.0).abs() <= TOLERANCE, "{name}: phototaxis {rapier:?} vs {kinematic:?}");
    assert!((rapier.1 - kinematic.1).abs() <= TOLERANCE, "{name}: largest cluster {rapier:?} vs {kinematic:?}");
}

#[test]
fn hand_made_lut_behaves_the_same_under_both_backends() {
    compare("hand-made", &|_| vec![kilobot_evolve::lutfile::hand_made_phototaxis(); 50]);
}

#[test]
fn random_luts_behave_the_same_under_both_backends() {
    compare("random", &|seed| {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        (0..50).map(|_| (0..GENOME_LEN).map(|_| rng.random::<f64>()).collect()).collect()
    });
}
