//! Determinism is a contract: the same config and seed give the same bytes,
//! whatever the number of threads. Digests are taken per part (poses,
//! readings, fitness, metrics) so that a failure names the part that moved.

use kilobot_controller::{Controller, GENOME_LEN, Lut, LutController, MotorCommand};
use kilobot_evolve::generations_csv;
use kilobot_evolve::{Cancel, Hooks, run_experiment};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting, SimOverrides};
use kilobot_sim::EvaluationSeed;

fn small(seed: u64) -> ExperimentConfig {
    let o = Overrides {
        settings: vec!["N".parse().unwrap(), "ODM".parse().unwrap()],
        trials: Some(3),
        generations: Some(4),
        sim: SimOverrides { ticks: Some(300), robots: Some(20), ..SimOverrides::default() },
        seed: Some(seed),
        ..Overrides::default()
    };
    ExperimentConfig::load("exp2a").unwrap().with_overrides(&o).unwrap()
}

#[test]
fn generations_csv_is_byte_identical_for_any_jobs() {
    let cfg = small(7);
    let one = generations_csv(&run_experiment(&cfg, 1, Hooks::new(&Cancel::new())).unwrap());
    let two = generations_csv(&run_experiment(&cfg, 2, Hooks::new(&Cancel::new())).unwrap());
    let four = generations_csv(&run_experiment(&cfg, 4, Hooks::new(&Cancel::new())).unwrap());
    assert_eq!(one, two);
    assert_eq!(one, four);
    assert_eq!(one.lines().count(), 1 + 2 * 3 * 4, "header plus settings x trials x generations rows");
    let other = generations_csv(&run_experiment(&small(8), 2, Hooks::new(&Cancel::new())).unwrap());
    assert_ne!(one, other, "a different seed must give different results");
}

#[test]
fn every_optimizer_is_deterministic_for_any_jobs_and_each_evolves_its_own_way() {
    let csv = |optimizer: &str, jobs| {
        let o = Overrides { optimizer: Some(optimizer.parse().unwrap()), trials: Some(2), ..Overrides::default() };
        let cfg = small(7).with_overrides(&o).unwrap();
        generations_csv(&run_experiment(&cfg, jobs, Hooks::new(&Cancel::new())).unwrap())
    };
    let ga = csv("ga", 1);
    for optimizer in ["cmaes", "es"] {
        let one = csv(optimizer, 1);
        assert_eq!(one, csv(optimizer, 2), "{optimizer} depends on the thread count");
        assert_ne!(one, ga, "{optimizer} ran as the GA");
    }
    assert_ne!(csv("cmaes", 1), csv("es", 1));
}

/// FNV-1a over the bit patterns of a stream of floats.
#[derive(Default)]
struct Digest(u64);
impl Digest {
    fn add(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3) ^ 0xcbf2_9ce4_8422_2325;
        }
    }
}

#[derive(Debug, PartialEq)]
struct Digests {
    poses: u64,
    readings: u64,
    fitness: u64,
    metrics: u64,
}

fn run_digests(seed: u64) -> Digests {
    let cfg = ExperimentConfig::load("exp1a").unwrap();
    let setting: Setting = "NDM".parse().unwrap();
    let index = cfg.index(&setting);
    let mut sim = cfg.simulation(&setting).unwrap();
    let mut controllers: Vec<LutController> = (0..cfg.sim.robots.count)
        .map(|i| {
            let genes: Vec<f64> = (0..GENOME_LEN).map(|g| ((i * 31 + g * 7) % 100) as f64 / 100.0).collect();
            LutController::new(Lut::from_genes(&genes).unwrap(), index)
        })
        .collect();
    sim.reset(EvaluationSeed { trial_seed: seed, index: 3 }).unwrap();
    let (mut poses, mut readings) = (Digest::default(), Digest::default());
    let mut commands = vec![MotorCommand::STOP; controllers.len()];
    for _ in 0..1000 {
        let sensors = sim.sense().to_vec();
        for (s, (c, cmd)) in sensors.iter().zip(controllers.iter_mut().zip(commands.iter_mut())) {
            readings.add(s.light);
            s.distances().iter().for_each(|&d| readings.add(d));
            *cmd = c.step(s);
        }
        sim.step(&commands);
        for p in sim.poses() {
            [p.x, p.y, p.theta].into_iter().for_each(|v| poses.add(v));
        }
    }
    let out = sim.outcome();
    let (mut fitness, mut metrics) = (Digest::default(), Digest::default());
    out.fitness.iter().for_each(|&f| fitness.add(f));
    let m = out.metrics;
    [m.mean_light_distance_m, m.phototaxis_fraction, m.clusters as f64, m.largest_cluster_fraction]
        .into_iter()
        .for_each(|v| metrics.add(v));
    Digests { poses: poses.0, readings: readings.0, fitness: fitness.0, metrics: metrics.0 }
}

#[test]
fn same_seed_same_trajectories_readings_fitness_and_metrics() {
    let a = run_digests(5);
    assert_eq!(a, run_digests(5));
    let b = run_digests(6);
    assert_ne!(a.poses, b.poses);
    assert_ne!(a.readings, b.readings);
}

#[test]
fn an_evaluation_does_not_depend_on_the_one_before() {
    // Reusing a Simulation must not leak state: evaluation 3 alone equals
    // evaluation 3 run after another evaluation on the same world.
    let cfg = small(1);
    let setting: Setting = "N".parse().unwrap();
    let genes: Vec<Vec<f64>> =
        (0..20).map(|i| (0..GENOME_LEN).map(|g| ((i + g) % 10) as f64 / 10.0).collect()).collect();
    let mut fresh = kilobot_evolve::Evaluator::new(&cfg, &setting).unwrap();
    let alone = fresh.evaluate(&genes, EvaluationSeed { trial_seed: 1, index: 3 }).unwrap();
    let mut reused = kilobot_evolve::Evaluator::new(&cfg, &setting).unwrap();
    reused.evaluate(&genes, EvaluationSeed { trial_seed: 1, index: 0 }).unwrap();
    let after = reused.evaluate(&genes, EvaluationSeed { trial_seed: 1, index: 3 }).unwrap();
    assert_eq!(alone, after);
}
