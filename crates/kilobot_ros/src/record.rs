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
    let mut bag = TrialBag::create(dir, cfg, mode)?;
    for r in results {
        bag.write_trial(r)?;
    }
    bag.finish()
}

/// The bag being written, trial after trial.
struct TrialBag {
    bag: Bag,
    cfg: ExperimentConfig,
    mode: RecordMode,
    /// How many trials are in it.
    written: usize,
}

impl TrialBag {
    fn create(dir: &Path, cfg: &ExperimentConfig, mode: &RecordMode) -> Result<TrialBag, RecordError> {
        let mut bag = Bag::create(&dir.join("bag"), &cfg.to_yaml(), Topic::of_graph(cfg.sim.robots.count).len())?;
        bag.write(&Topic::Arena.name(), 0, &traffic::arena(cfg.sim.arena.size_m))?;
        Ok(TrialBag { bag, cfg: cfg.clone(), mode: mode.clone(), written: 0 })
    }

    /// Writes the next trial of the run: its recorded traffic and every
    /// generation's statistics and population.
    fn write_trial(&mut self, r: &TrialResult) -> Result<(), RecordError> {
        kilobot_bag::release_free_memory();
        let cfg = &self.cfg;
        let timeline = Timeline::of(cfg);
        for (g, rec) in r.generations.iter().enumerate() {
            let pop = r.history.get(g).unwrap_or(&r.final_population);
            if self.mode.traffic_of(g, r.generations.len()) {
                let shown = shown_evaluation(cfg, pop, r.trial_seed, g);
                let at = timeline.shown_start(self.written, g, shown.position);
                record_evaluation(&mut self.bag, cfg, r.setting, &shown, at)?;
            }
            let end = timeline.generation_end_ns(self.written, g);
            self.bag.write(&Topic::Generation.name(), end, &generation_stats(rec))?;
            self.bag.write(&Topic::Population.name(), end, &population_msg(r.setting, r.trial, g, pop))?;
        }
        self.written += 1;
        Ok(())
    }

    fn finish(self) -> Result<(), RecordError> {
        Ok(self.bag.finish()?)
    }
}

/// The bag of a run written beside the evolution, on a thread of its own:
/// each trial goes in as soon as it and every trial before it have
/// finished, rather than all of them after the run. It writes the very
/// bytes [`record`] writes from the same results.
///
/// Give it each finished trial ([`BagWriter::trial_done`], from the run's
/// progress hook), then the run's results ([`BagWriter::finish`]), which
/// writes what the hook did not give (trials cut short, trials resumed
/// from checkpoints) and closes the bag. It holds a finished trial until
/// the trials before it are written: with trials started in order, about
/// as many as the run has jobs.
pub struct BagWriter {
    sender: std::sync::mpsc::Sender<TrialResult>,
    /// Gives the bag back once the run has ended.
    thread: std::thread::JoinHandle<Result<TrialBag, RecordError>>,
}

impl BagWriter {
    /// Creates `dir/bag/` and starts writing it; `None` for [`RecordMode::None`].
    pub fn start(dir: &Path, cfg: &ExperimentConfig, mode: &RecordMode) -> Result<Option<BagWriter>, RecordError> {
        if *mode == RecordMode::None {
            return Ok(None);
        }
        // Created here, so that a bag that cannot be created fails the run
        // before any evolution; then moved to the thread.
        let mut bag = TrialBag::create(dir, cfg, mode)?;
        let (sender, trials) = std::sync::mpsc::channel::<TrialResult>();
        let thread = std::thread::Builder::new()
            .name("bag writer".into())
            .spawn(move || {
                let order = bag.cfg.trial_order();
                let mut waiting = std::collections::BTreeMap::new();
                // Until the run ends (the sender is dropped): trials in the
                // run's order, each once every trial before it is written.
                for r in trials.iter() {
                    if let Some(i) = order.iter().position(|&(s, t)| s == r.setting && t == r.trial) {
                        waiting.insert(i, r);
                    }
                    while let Some(r) = waiting.remove(&bag.written) {
                        bag.write_trial(&r)?;
                    }
                }
                Ok(bag)
            })
            .map_err(BagError::Io)?;
        Ok(Some(BagWriter { sender, thread }))
    }

    /// A trial that ran all its generations.
    pub fn trial_done(&self, result: &TrialResult) {
        // A send fails only once the thread has stopped on an error, which
        // `finish` reports.
        let _ = self.sender.send(result.clone());
    }

    /// Writes the trials of `results` (the run's, in its order) not yet in
    /// the bag, and the bag's summary.
    pub fn finish(self, results: &[TrialResult]) -> Result<(), RecordError> {
        let BagWriter { sender, thread } = self;
        drop(sender);
        let mut bag = thread.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        for r in results.iter().skip(bag.written) {
            bag.write_trial(r)?;
        }
        bag.finish()
    }
}

/// Each finished trial goes into the bag as the run reports it.
impl kilobot_evolve::Progress for BagWriter {
    fn trial_done(&self, result: &TrialResult) {
        BagWriter::trial_done(self, result);
    }
}

/// Where a run's messages lie on its one simulated timeline: trial after
/// trial in the run's order, generation after generation, each taking the
/// simulated time of all its evaluations, recorded or not.
#[derive(Clone, Copy, Debug)]
pub struct Timeline {
    ticks: u64,
    generation_ticks: u64,
    generations: u64,
    tick_s: f64,
}

impl Timeline {
    pub fn of(cfg: &ExperimentConfig) -> Timeline {
        Timeline {
            ticks: cfg.sim.ticks,
            generation_ticks: cfg.sim.ticks * cfg.runs_per_generation() as u64,
            generations: cfg.generations as u64,
            tick_s: cfg.sim.tick_s,
        }
    }

    /// The global tick at which generation `g` of the trial at `position`
    /// in the run's order (`ExperimentConfig::trial_order`) starts.
    pub fn generation_start(&self, position: usize, g: usize) -> u64 {
        (position as u64 * self.generations + g as u64) * self.generation_ticks
    }

    /// The global tick at which evaluation `evaluation` of that generation starts.
    pub fn shown_start(&self, position: usize, g: usize, evaluation: usize) -> u64 {
        self.generation_start(position, g) + evaluation as u64 * self.ticks
    }

    /// The log time of that generation's statistics and population: its end.
    pub fn generation_end_ns(&self, position: usize, g: usize) -> u64 {
        tick_ns(self.generation_start(position, g) + self.generation_ticks, self.tick_s)
    }
}

/// One tick of an evaluation run again for its messages.
pub struct TickTraffic<'a> {
    /// The global tick (the simulator's clock).
    pub tick: u64,
    /// Its log time.
    pub time_ns: u64,
    /// The world's messages.
    pub state: traffic::TickState,
    /// Robot i's readings and command at index i.
    pub sensors: &'a [Sensors],
    pub commands: &'a [MotorCommand],
}

/// The shown evaluation `shown` of `setting` run again from its seed, at
/// global ticks from `start`, each tick's messages handed to `each` in
/// publishing order; the first error `each` gives ends it.
pub fn evaluation_traffic<E: From<EvolveError>>(
    cfg: &ExperimentConfig,
    setting: Setting,
    shown: &ShownEvaluation,
    start: u64,
    mut each: impl FnMut(&TickTraffic<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let mut ev = Evaluator::new(cfg, &setting).map_err(|e| E::from(EvolveError::from(e)))?;
    let tick_s = cfg.sim.tick_s;
    let mut failure: Option<E> = None;
    ev.evaluate_traced(
        &shown.swarm,
        shown.seed,
        |sim, sensors, commands| {
            if failure.is_some() {
                return;
            }
            let tick = start + sim.tick();
            let t = TickTraffic {
                tick,
                time_ns: tick_ns(tick, tick_s),
                state: traffic::tick_state(sim, tick),
                sensors,
                commands,
            };
            if let Err(e) = each(&t) {
                failure = Some(e);
            }
        },
        |_| {},
    )
    .map_err(E::from)?;
    failure.map_or(Ok(()), Err)
}

/// Every message one evaluation produces, at global ticks from `start`.
fn record_evaluation(
    bag: &mut Bag,
    cfg: &ExperimentConfig,
    setting: Setting,
    shown: &ShownEvaluation,
    start: u64,
) -> Result<(), RecordError> {
    let clock = bag.channel(&Topic::Clock.name());
    let poses = bag.channel(&Topic::Poses.name());
    let lights = bag.channel(&Topic::Lights.name());
    let markers = bag.channel(&Topic::Markers.name());
    let mut robots = Vec::with_capacity(shown.swarm.len());
    for i in 0..shown.swarm.len() {
        let [light, neighbours, motor_cmd] = RobotTopic::ALL.map(|r| Topic::Robot(i, r).name());
        robots.push((bag.channel(&light), bag.channel(&neighbours), bag.channel(&motor_cmd)));
    }
    evaluation_traffic(cfg, setting, shown, start, |m: &TickTraffic<'_>| -> Result<(), RecordError> {
        let (t, tick) = (m.time_ns, m.tick);
        bag.write_to(clock, t, &m.state.clock)?;
        bag.write_to(poses, t, &m.state.poses)?;
        bag.write_to(lights, t, &m.state.lights)?;
        if let Some(markers_now) = &m.state.markers {
            bag.write_to(markers, t, markers_now)?;
        }
        for ((s, c), &(light, neighbours, motor_cmd)) in m.sensors.iter().zip(m.commands).zip(&robots) {
            bag.write_to(light, t, &traffic::light_reading(tick, s))?;
            bag.write_to(neighbours, t, &traffic::neighbours(tick, s))?;
            bag.write_to(motor_cmd, t, &traffic::motor_command(tick, c))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_evolve::{Cancel, Hooks, Overrides, SimOverrides, run_experiment};

    #[test]
    fn a_bag_written_beside_the_run_is_the_bag_written_after_it() {
        let overrides = Overrides {
            settings: vec!["N".parse().unwrap(), "O".parse().unwrap()],
            trials: Some(2),
            generations: Some(2),
            sim: SimOverrides { ticks: Some(60), robots: Some(8), ..Default::default() },
            ..Default::default()
        };
        let cfg = ExperimentConfig::resolve("exp1a", &overrides).unwrap();
        let cancel = Cancel::default();
        let results = run_experiment(&cfg, 1, Hooks::new(&cancel)).unwrap();
        let after = tempfile::tempdir().unwrap();
        record(after.path(), &cfg, &results, &RecordMode::All).unwrap();
        let bytes = |dir: &Path| std::fs::read(dir.join("bag/bag_0.mcap")).unwrap();

        // Trials arriving out of order, or only some of them (the rest from the results).
        for given in [vec![3, 2, 1, 0], vec![1, 0], vec![2], vec![]] {
            let beside = tempfile::tempdir().unwrap();
            let writer = BagWriter::start(beside.path(), &cfg, &RecordMode::All).unwrap().unwrap();
            for &i in &given {
                writer.trial_done(&results[i]);
            }
            writer.finish(&results).unwrap();
            assert!(bytes(beside.path()) == bytes(after.path()), "trials {given:?} given beside the run");
            let meta = |dir: &Path| std::fs::read(dir.join("bag/metadata.yaml")).unwrap();
            assert_eq!(meta(beside.path()), meta(after.path()));
        }
        assert!(BagWriter::start(after.path(), &cfg, &RecordMode::None).unwrap().is_none());
    }
}
