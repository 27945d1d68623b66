//! Validation of simulator and controller together (MODEL.md §10): the hand-made
//! phototaxis LUT (rows 1-5 stop, rows 6-10 drive in wide arcs), given to
//! every robot in exp1a with setting ND, gathers a clear majority of the
//! swarm within 0.2 m of the light; random LUTs do not.

use kilobot_controller::GENOME_LEN;
use kilobot_evolve::Evaluator;
use kilobot_evolve::ExperimentConfig;
use kilobot_sim::{EvaluationSeed, PhysicsBackend};
use rand::{Rng, SeedableRng};

/// Share of robots near the light after one exp1a evaluation in setting ND,
/// robot i running `genes_for(i)`.
fn phototaxis_share(backend: PhysicsBackend, genes_for: impl Fn(usize) -> Vec<f64>, seed: u64) -> f64 {
    let mut cfg = ExperimentConfig::load("exp1a").unwrap();
    cfg.sim.physics.backend = backend;
    let swarm: Vec<Vec<f64>> = (0..cfg.sim.robots.count).map(genes_for).collect();
    let mut evaluator = Evaluator::new(&cfg, &"ND".parse().unwrap()).unwrap();
    evaluator.evaluate(&swarm, EvaluationSeed { trial_seed: seed, index: 0 }).unwrap().metrics.phototaxis_fraction
}

#[test]
fn hand_made_lut_gathers_the_swarm_at_the_light_and_random_luts_do_not() {
    for backend in [PhysicsBackend::Kinematic, PhysicsBackend::Rapier2d] {
        check(backend);
    }
}

fn check(backend: PhysicsBackend) {
    let mut hand = vec![];
    let mut random = vec![];
    for seed in 1..=4u64 {
        hand.push(phototaxis_share(backend, |_| kilobot_evolve::lutfile::hand_made_phototaxis(), seed));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let luts: Vec<Vec<f64>> = (0..50).map(|_| (0..GENOME_LEN).map(|_| rng.random::<f64>()).collect()).collect();
        random.push(phototaxis_share(backend, |i| luts[i].clone(), seed));
    }
    eprintln!("{backend:?}: hand-made LUT phototaxis shares: {hand:?}; random LUTs: {random:?}");
    for (seed, share) in hand.iter().enumerate() {
        assert!(
            *share >= 0.6,
            "{backend:?} seed {}: only {share} of robots within 0.2 m of the light with the hand-made LUT",
            seed + 1
        );
    }
    for (seed, share) in random.iter().enumerate() {
        assert!(*share <= 0.25, "{backend:?} seed {}: {share} of robots near the light with random LUTs", seed + 1);
    }
}
