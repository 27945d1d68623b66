//! What the embedded run records into its rosbag2 bag (`DIR/bag/`), on one
//! simulated timeline: trial after trial, generation after generation, each
//! generation's evaluations taking their simulated time whether recorded or
//! not, so the bag plays as one clock. The traffic of a recorded generation
//! is that of its shown evaluation (`shown_evaluation`: the one the
//! snapshots draw), run again from its seed, which gives the very messages
//! the evaluation produced, built by [`crate::traffic`] as the simulator
//! node builds them.

use crate::graph::{generation_stats, population_msg};
use crate::traffic;
use kilobot_bag::{Bag, BagError, RecordMode};
use kilobot_controller::{MotorCommand, Sensors};
use kilobot_evolve::generation::{ShownEvaluation, shown_evaluation};
use kilobot_evolve::{Evaluator, EvolveError, ExperimentConfig, Setting, TrialResult};
use kilobot_msgs::tick_ns;
use kilobot_msgs::topics::{RobotTopic, Topic};
use kilobot_sim::Simulation;
use std::path::Path;

/// Why a run's bag could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("re-running a recorded evaluation: {0}")]
    Evaluation(#[from] EvolveError),
}

/// Writes `dir/bag/` for `results` as `mode` asks (nothing for `None`).
pub fn record(
    dir: &Path,
    cfg: &ExperimentConfig,
    results: &[TrialResult],
    mode: &RecordMode,
) -> Result<(), RecordError> {
    if *mode == RecordMode::None {
        return Ok(());
    }
    let mut bag = Bag::create(&dir.join("bag"), &cfg.to_yaml(), Topic::of_graph(cfg.sim.robots.count).len())?;
    let tick_s = cfg.sim.tick_s;
    let gen_ticks = cfg.sim.ticks * cfg.runs_per_generation() as u64;
    bag.write(&Topic::Arena.name(), 0, &traffic::arena(cfg.sim.arena.size_m))?;
    for (k, r) in results.iter().enumerate() {
        let trial_start = k as u64 * cfg.generations as u64 * gen_ticks;
        for (g, rec) in r.generations.iter().enumerate() {
            let start = trial_start + g as u64 * gen_ticks;
            let pop = r.history.get(g).unwrap_or(&r.final_population);
            if mode.traffic_of(g, r.generations.len()) {
                let shown = shown_evaluation(cfg, pop, r.trial_seed, g);
                let at = start + shown.position as u64 * cfg.sim.ticks;
                record_evaluation(&mut bag, cfg, r.setting, &shown, at)?;
            }
            let end = tick_ns(start + gen_ticks, tick_s);
            bag.write(&Topic::Generation.name(), end, &generation_stats(rec))?;
            bag.write(&Topic::Population.name(), end, &population_msg(r.setting, r.trial, g, pop))?;
        }
    }
    Ok(bag.finish()?)
}

/// Every message one evaluation produces, at global ticks from `start`.
fn record_evaluation(
    bag: &mut Bag,
    cfg: &ExperimentConfig,
    setting: Setting,
    shown: &ShownEvaluation,
    start: u64,
) -> Result<(), RecordError> {
    let mut ev = Evaluator::new(cfg, &setting).map_err(EvolveError::from)?;
    let tick_s = cfg.sim.tick_s;
    let names: Vec<[String; 3]> =
        (0..shown.swarm.len()).map(|i| RobotTopic::ALL.map(|r| Topic::Robot(i, r).name())).collect();
    let [clock, poses, lights, markers] = [Topic::Clock, Topic::Poses, Topic::Lights, Topic::Markers].map(Topic::name);
    let mut emit = |sim: &Simulation, sensors: &[Sensors], commands: &[MotorCommand]| -> Result<(), BagError> {
        let tick = start + sim.tick();
        let t = tick_ns(tick, tick_s);
        let state = traffic::tick_state(sim, tick);
        bag.write(&clock, t, &state.clock)?;
        bag.write(&poses, t, &state.poses)?;
        bag.write(&lights, t, &state.lights)?;
        if let Some(m) = &state.markers {
            bag.write(&markers, t, m)?;
        }
        for ((s, c), [light, neighbours, motor_cmd]) in sensors.iter().zip(commands).zip(&names) {
            bag.write(light, t, &traffic::light_reading(tick, s))?;
            bag.write(neighbours, t, &traffic::neighbours(tick, s))?;
            bag.write(motor_cmd, t, &traffic::motor_command(tick, c))?;
        }
        Ok(())
    };
    let mut failure: Option<BagError> = None;
    ev.evaluate_traced(
        &shown.swarm,
        shown.seed,
        |sim, s, c| {
            if failure.is_none()
                && let Err(e) = emit(sim, s, c)
            {
                failure = Some(e);
            }
        },
        |_| {},
    )?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
