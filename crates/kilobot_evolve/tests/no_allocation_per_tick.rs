//! The hot loop does not allocate: once an evaluation is running, a tick
//! (sensing, radio, controllers, fitness, physics) makes no heap allocation
//! on the kinematic backend. On rapier2d our code adds none either, but
//! rapier's own pipeline allocates a few times per step (6.3 per step
//! measured with rapier2d 0.36): the test bounds that so that a regression
//! shows. Counted with a counting global allocator, on the measuring
//! thread only: the test harness's own threads may allocate meanwhile.

use kilobot_controller::{Controller, GENOME_LEN, Lut, LutController, MotorCommand};
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_sim::{EvaluationSeed, PhysicsBackend, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Set on the thread whose allocations count (const: reading it never allocates).
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations during 1000 ticks, after 500 ticks of warm-up.
fn allocations_per_1000_ticks(backend: PhysicsBackend) -> usize {
    let mut cfg = ExperimentConfig::load("exp2a").unwrap();
    cfg.sim.physics.backend = backend;
    cfg.sim.comm.conflicts = true;
    cfg.sim.comm.drop_probability = 0.1;
    let setting: Setting = "NDM".parse().unwrap();
    let index = cfg.index(&setting);
    let mut sim = cfg.simulation(&setting).unwrap();
    let mut controllers: Vec<LutController> = (0..cfg.sim.robots.count)
        .map(|i| {
            let genes: Vec<f64> = (0..GENOME_LEN).map(|g| ((i * 13 + g * 29) % 100) as f64 / 100.0).collect();
            LutController::new(Lut::from_genes(&genes).unwrap(), index)
        })
        .collect();
    sim.reset(EvaluationSeed { trial_seed: 2, index: 0 }).unwrap();
    let mut commands = vec![MotorCommand::STOP; controllers.len()];
    let mut tick = |sim: &mut Simulation| {
        let sensors = sim.sense();
        for ((c, s), cmd) in controllers.iter_mut().zip(sensors).zip(commands.iter_mut()) {
            *cmd = c.step(s);
        }
        sim.step(&commands);
    };
    for _ in 0..500 {
        tick(&mut sim);
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTED.with(|c| c.set(true));
    for _ in 0..1000 {
        tick(&mut sim);
    }
    COUNTED.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn ticks_do_not_allocate() {
    // One test function, so that no other test thread allocates meanwhile.
    // The count must see allocations at all, or it proves nothing:
    COUNTED.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    std::hint::black_box(vec![1u8; 64]);
    assert!(ALLOCATIONS.load(Ordering::Relaxed) > before, "the counting allocator counts nothing");
    COUNTED.with(|c| c.set(false));
    let kinematic = allocations_per_1000_ticks(PhysicsBackend::Kinematic);
    let rapier = allocations_per_1000_ticks(PhysicsBackend::Rapier2d);
    eprintln!("allocations per 1000 ticks: kinematic {kinematic}, rapier2d {rapier}");
    assert_eq!(kinematic, 0, "the kinematic tick allocates");
    assert!(rapier <= 10_000, "rapier2d allocates {rapier} times in 1000 ticks (was 6345)");
}
