//! End-to-end simulation speed: one tick (sensors, noise, radio, controller,
//! fitness, physics) and one whole evaluation, at 50, 500 and 5000 robots,
//! plus the physics step alone to show where the time goes.
//!
//! The arena grows with the swarm so that the density stays that of the
//! paper (50 robots per square metre). Throughput is in robot-ticks.
//!
//!     cargo bench --bench simulation

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kilobot_controller::{Controller, GENOME_LEN, Lut, LutController, MotorCommand};
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_sim::{EvaluationSeed, KinematicPhysics, Physics, PhysicsBackend, RapierPhysics, Simulation};
use rand::{Rng, SeedableRng};
use std::hint::black_box;

const BACKENDS: [(&str, PhysicsBackend); 2] =
    [("kinematic", PhysicsBackend::Kinematic), ("rapier2d", PhysicsBackend::Rapier2d)];

fn setup(backend: PhysicsBackend, robots: usize, ticks: u64) -> (Simulation, Vec<LutController>) {
    let mut cfg = ExperimentConfig::load("exp1a").unwrap();
    cfg.sim.physics.backend = backend;
    cfg.sim.robots.count = robots;
    cfg.sim.arena.size_m = (robots as f64 / 50.0).sqrt();
    cfg.sim.ticks = ticks;
    let setting: Setting = "NDM".parse().unwrap();
    let index = cfg.index(&setting);
    let sim = cfg.simulation(&setting).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let controllers = (0..robots)
        .map(|_| {
            let genes: Vec<f64> = (0..GENOME_LEN).map(|_| rng.random()).collect();
            LutController::new(Lut::from_genes(&genes).unwrap(), index)
        })
        .collect();
    (sim, controllers)
}

fn tick(sim: &mut Simulation, controllers: &mut [LutController], commands: &mut [MotorCommand]) {
    let sensors = sim.sense();
    for ((c, s), cmd) in controllers.iter_mut().zip(sensors).zip(commands.iter_mut()) {
        *cmd = c.step(s);
    }
    sim.step(commands);
}

fn bench_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("tick");
    for (name, backend) in BACKENDS {
        for robots in [50, 500, 5000] {
            // As many ticks as a config may ask: the tick benchmark never reaches the end.
            let (mut sim, mut controllers) = setup(backend, robots, kilobot_sim::MAX_TICKS);
            sim.reset(EvaluationSeed { trial_seed: 1, index: 0 }).unwrap();
            let mut commands = vec![MotorCommand::STOP; robots];
            for _ in 0..200 {
                tick(&mut sim, &mut controllers, &mut commands);
            }
            g.throughput(Throughput::Elements(robots as u64));
            g.bench_with_input(BenchmarkId::new(name, robots), &robots, |b, _| {
                b.iter(|| tick(&mut sim, &mut controllers, black_box(&mut commands)))
            });
        }
    }
    g.finish();
}

fn bench_physics(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics_step");
    for (name, backend) in BACKENDS {
        for robots in [50, 500, 5000] {
            let (mut sim, _) = setup(backend, robots, 10);
            sim.reset(EvaluationSeed { trial_seed: 1, index: 0 }).unwrap();
            let mut poses = sim.poses().to_vec();
            let mut physics: Box<dyn Physics> = match backend {
                PhysicsBackend::Rapier2d => Box::new(RapierPhysics::new(sim.config())),
                PhysicsBackend::Kinematic => Box::new(KinematicPhysics::new(sim.config())),
            };
            physics.reset(&poses);
            let commands: Vec<MotorCommand> =
                (0..robots).map(|i| MotorCommand { left: 1.0, right: if i % 2 == 0 { 0.9 } else { 0.5 } }).collect();
            g.throughput(Throughput::Elements(robots as u64));
            g.bench_with_input(BenchmarkId::new(name, robots), &robots, |b, _| {
                b.iter(|| physics.step(black_box(&commands), &mut poses))
            });
        }
    }
    g.finish();
}

fn bench_evaluation(c: &mut Criterion) {
    let mut g = c.benchmark_group("evaluation");
    g.sample_size(10);
    // Ticks per evaluation: the paper's 5000 at 50 robots; fewer for the big
    // swarms so that one sample stays under a few seconds.
    for (name, backend) in BACKENDS {
        for (robots, ticks) in [(50usize, 5000u64), (500, 1000), (5000, 100)] {
            let (mut sim, mut controllers) = setup(backend, robots, ticks);
            g.throughput(Throughput::Elements(robots as u64 * ticks));
            let mut index = 0;
            g.bench_with_input(BenchmarkId::new(format!("{name}/{ticks}_ticks"), robots), &robots, |b, _| {
                b.iter(|| {
                    index += 1;
                    sim.reset(EvaluationSeed { trial_seed: 1, index }).unwrap();
                    black_box(sim.run(&mut controllers))
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_tick, bench_physics, bench_evaluation);
criterion_main!(benches);
