//! Every size a config can ask for has a documented maximum: the largest
//! allowed value is accepted, one past it refused naming the field, and no
//! numeric value (a proptest over the config's numbers) makes validation,
//! building the simulation or placing the swarm panic or abort.

use kilobot_evolve::experiment::{MAX_GENERATIONS, MAX_TRIALS};
use kilobot_evolve::{ExperimentConfig, Overrides, SimOverrides};
use kilobot_sim::{EvaluationSeed, MAX_ARENA_M, MAX_ROBOTS, MAX_TICKS};
use proptest::prelude::*;

fn small() -> ExperimentConfig {
    let mut cfg = ExperimentConfig::load("exp1a").unwrap();
    cfg.settings.truncate(1);
    cfg.trials = 1;
    cfg.generations = 1;
    cfg
}

fn field_of(cfg: ExperimentConfig) -> String {
    cfg.validate().map(|_| "accepted".to_string()).unwrap_or_else(|e| e.field)
}

#[test]
fn the_largest_allowed_values_pass_and_one_past_them_is_refused() {
    let with = |f: &dyn Fn(&mut ExperimentConfig)| {
        let mut c = small();
        f(&mut c);
        field_of(c)
    };
    assert_eq!(with(&|c| c.generations = MAX_GENERATIONS), "accepted");
    assert_eq!(with(&|c| c.generations = MAX_GENERATIONS + 1), "generations");
    assert_eq!(with(&|c| c.trials = MAX_TRIALS), "accepted");
    assert_eq!(with(&|c| c.trials = MAX_TRIALS + 1), "trials");
    assert_eq!(with(&|c| c.sim.ticks = MAX_TICKS), "accepted");
    assert_eq!(with(&|c| c.sim.ticks = MAX_TICKS + 1), "sim.ticks");
    assert_eq!(with(&|c| c.sim.arena.size_m = MAX_ARENA_M), "accepted");
    assert_eq!(with(&|c| c.sim.arena.size_m = MAX_ARENA_M * 1.001), "sim.arena.size_m");
    assert_eq!(with(&|c| c.sim.arena.size_m = 1e12), "sim.arena.size_m");
    let big_swarm = |n: usize| {
        move |c: &mut ExperimentConfig| {
            c.sim.arena.size_m = 20.0;
            c.sim.robots.count = n;
        }
    };
    assert_eq!(with(&big_swarm(MAX_ROBOTS)), "accepted");
    assert_eq!(with(&big_swarm(MAX_ROBOTS + 1)), "sim.robots.count");
    // What the run would hold in memory is bounded as a whole.
    assert_eq!(with(&|c| c.trials = MAX_TRIALS), "accepted");
    assert_eq!(
        with(&|c| {
            c.trials = 1000;
            c.generations = 10_000;
        }),
        "generations"
    );
    assert!(small().planned_memory_bytes() > 0);
    let e = small().with_overrides(&Overrides { mutation_rate: Some(1.5), ..Overrides::default() }).unwrap_err();
    assert_eq!(e.field, "ga.mutation_rate", "a rate is a probability even where no setting mutates");
    let o = Overrides { sim: SimOverrides { ticks: Some(0), ..SimOverrides::default() }, ..Overrides::default() };
    assert_eq!(small().with_overrides(&o).unwrap_err().field, "sim.ticks");
}

/// A file is judged with the command line's overrides applied: one too
/// large to run whole (5000 robots, 150 generations, 10 trials of 6
/// settings: 7 GiB of populations) runs a generation at a time, and is
/// refused, naming the field, when the overrides leave it too large.
#[test]
fn a_file_is_validated_with_its_overrides_applied() {
    let text = ExperimentConfig::load("exp1a")
        .unwrap()
        .to_yaml()
        .replace("count: 50", "count: 5000")
        .replace("size_m: 1.0", "size_m: 10.0");
    assert!(text.contains("count: 5000") && text.contains("size_m: 10.0"));
    let path = std::env::temp_dir().join(format!("kilobots-big-{}.yaml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let path = path.to_str().unwrap();
    assert!(
        matches!(ExperimentConfig::load(path), Err(kilobot_evolve::LoadError::Invalid(e)) if e.field == "generations")
    );
    let one = Overrides { trials: Some(1), generations: Some(1), ..Overrides::default() };
    assert_eq!(ExperimentConfig::resolve(path, &one).unwrap().generations, 1);
    let zero = Overrides { sim: SimOverrides { ticks: Some(0), ..SimOverrides::default() }, ..one };
    assert!(
        matches!(ExperimentConfig::resolve(path, &zero), Err(kilobot_evolve::LoadError::Invalid(e)) if e.field == "sim.ticks")
    );
    std::fs::remove_file(path).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn no_number_makes_a_config_panic(
        size in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0), 1e-6..1e13f64],
        radius in prop_oneof![Just(f64::NAN), Just(0.0), 1e-6..10.0f64],
        robots in prop_oneof![0usize..600, Just(usize::MAX)],
        ticks in prop_oneof![Just(0u64), 1u64..10, Just(u64::MAX)],
        range in prop_oneof![Just(f64::NAN), Just(0.0), 1e-3..1e7f64],
        generations in prop_oneof![Just(0usize), 1usize..5, Just(usize::MAX)],
        trials in prop_oneof![Just(0usize), 1usize..5, Just(usize::MAX)],
        k in prop_oneof![Just(0usize), 1usize..5, Just(usize::MAX)],
        rate in prop_oneof![Just(f64::NAN), -1.0..2.0f64],
    ) {
        let mut cfg = small();
        cfg.sim.arena.size_m = size;
        cfg.sim.robots.radius_m = radius;
        cfg.sim.robots.count = robots;
        cfg.sim.ticks = ticks;
        cfg.sim.comm.range_mm = range;
        cfg.generations = generations;
        cfg.trials = trials;
        cfg.evaluations_per_generation = k;
        cfg.ga.crossover_rate = rate;
        if cfg.validate().is_ok() {
            let setting = cfg.settings[0];
            let mut sim = cfg.simulation(&setting).expect("a valid config builds");
            // Placement either succeeds or says it cannot; it never panics.
            let _ = sim.reset(EvaluationSeed { trial_seed: 1, index: 0 });
        }
    }
}
