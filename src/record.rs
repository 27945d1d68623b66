//! What a run records into its rosbag2 bag (`DIR/bag/`), on one simulated
//! timeline: trial after trial, generation after generation, each
//! generation's evaluations taking their simulated time whether recorded or
//! not, so the bag plays as one clock. The traffic of a recorded generation
//! is that of its first evaluation, run again from its seed, which gives
//! the very messages the evaluation produced.

use crate::Evaluator;
use crate::bag::Bag;
use crate::evolve::{EvolveError, Individual, TrialResult};
use crate::experiment::{EvaluationMode, ExperimentConfig};
use crate::setting::Setting;
use kilobot_msgs as wire;
use kilobot_ros::state;
use kilobot_sim_node::EvaluationSeed;
use std::io;
use std::path::Path;
use std::str::FromStr;

/// `--record`: what goes into the bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RecordMode {
    /// No bag.
    None,
    /// GA statistics and LUTs of every generation.
    Stats,
    /// As `stats`, plus the full traffic of each trial's final generation (the default).
    Final,
    /// As `stats`, plus the full traffic of every generation.
    All,
    /// As `stats`, plus the full traffic of the listed generations (0-based).
    Gens(Vec<usize>),
}

impl RecordMode {
    /// Whether generation `g` of `generations` has its traffic recorded.
    pub fn traffic_of(&self, g: usize, generations: usize) -> bool {
        match self {
            RecordMode::None | RecordMode::Stats => false,
            RecordMode::Final => g + 1 == generations,
            RecordMode::All => true,
            RecordMode::Gens(list) => list.contains(&g),
        }
    }
}

impl FromStr for RecordMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(RecordMode::None),
            "stats" => Ok(RecordMode::Stats),
            "final" => Ok(RecordMode::Final),
            "all" => Ok(RecordMode::All),
            _ => match s.strip_prefix("gens=") {
                Some(list) => list
                    .split(',')
                    .map(|g| {
                        g.trim()
                            .parse::<usize>()
                            .map_err(|_| format!("--record gens=LIST: '{g}' is not a generation number"))
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map(RecordMode::Gens),
                None => Err(format!("unknown record mode '{s}': none, stats, final, all or gens=0,10,149")),
            },
        }
    }
}

/// Markers go into the bag every this many ticks (poses every tick).
const MARKERS_EVERY: u64 = 10;

fn io_err(e: EvolveError) -> io::Error {
    io::Error::other(e.to_string())
}

/// Evaluations one generation runs (their simulated time is on the timeline).
fn evaluations_per_generation(cfg: &ExperimentConfig) -> u64 {
    let clones = if cfg.evaluation == EvaluationMode::Clonal { cfg.sim.robots.count } else { 1 };
    (cfg.evaluations_per_generation * clones) as u64
}

/// Writes `dir/bag/` for `results` as `mode` asks (nothing for `None`).
pub fn record(dir: &Path, cfg: &ExperimentConfig, results: &[TrialResult], mode: &RecordMode) -> io::Result<()> {
    if *mode == RecordMode::None {
        return Ok(());
    }
    let topics = crate::ros::graph_topics(cfg.sim.robots.count).len();
    let mut bag = Bag::create(&dir.join("bag"), &cfg.to_yaml(), topics)?;
    let tick_s = cfg.sim.tick_s;
    let ns = |tick: u64| (tick as f64 * tick_s * 1e9).round() as u64;
    let gen_ticks = cfg.sim.ticks * evaluations_per_generation(cfg);
    bag.write("/kilobots/arena", "visualization_msgs/msg/MarkerArray", 0, &state::arena(cfg.sim.arena.size_m))?;
    for (k, r) in results.iter().enumerate() {
        let trial_start = k as u64 * cfg.generations as u64 * gen_ticks;
        for (g, rec) in r.generations.iter().enumerate() {
            let start = trial_start + g as u64 * gen_ticks;
            if mode.traffic_of(g, r.generations.len()) {
                let swarm = match r.history.get(g) {
                    Some(pop) => swarm_of(cfg, pop),
                    None => swarm_of(cfg, &r.final_population),
                };
                let seed =
                    EvaluationSeed { trial_seed: r.trial_seed, index: (g * cfg.evaluations_per_generation) as u64 };
                record_evaluation(&mut bag, cfg, &r.setting, &swarm, seed, start)?;
            }
            let end = ns(start + gen_ticks);
            bag.write("/ga/generation", "kilobot_msgs/msg/GenerationStats", end, &crate::ros::generation_stats(rec))?;
            let pop = r.history.get(g).unwrap_or(&r.final_population);
            let population = crate::ros::population_msg(&r.setting, r.trial, g, pop);
            bag.write("/ga/population", "kilobot_msgs/msg/Population", end, &population)?;
        }
    }
    bag.finish()
}

/// The swarm of a generation's first evaluation.
fn swarm_of(cfg: &ExperimentConfig, pop: &[Individual]) -> Vec<Vec<f64>> {
    match cfg.evaluation {
        EvaluationMode::Heterogeneous => pop.iter().map(|i| i.genes.clone()).collect(),
        EvaluationMode::Clonal => vec![pop.first().map(|i| i.genes.clone()).unwrap_or_default(); pop.len()],
    }
}

/// Every message one evaluation produces, at global ticks from `start`.
fn record_evaluation(
    bag: &mut Bag,
    cfg: &ExperimentConfig,
    setting: &str,
    swarm: &[Vec<f64>],
    seed: EvaluationSeed,
    start: u64,
) -> io::Result<()> {
    let setting: Setting = setting.parse().map_err(io::Error::other)?;
    let mut ev = Evaluator::new(cfg, &setting).map_err(|e| io::Error::other(e.to_string()))?;
    let tick_s = cfg.sim.tick_s;
    let topics: Vec<[String; 3]> = (0..swarm.len())
        .map(|i| [format!("/kilobot_{i}/light"), format!("/kilobot_{i}/neighbours"), format!("/kilobot_{i}/motor_cmd")])
        .collect();
    let mut failure: Option<io::Error> = None;
    let mut emit =
        |sim: &kilobot_sim_node::Simulation,
         readings: Option<(&[kilobot_controller_node::Sensors], &[kilobot_controller_node::MotorCommand])>|
         -> io::Result<()> {
            let tick = start + sim.tick();
            let stamp = wire::Time::of_tick(tick, tick_s);
            let t = (tick as f64 * tick_s * 1e9).round() as u64;
            let header = state::header(stamp.clone());
            bag.write("/clock", "rosgraph_msgs/msg/Clock", t, &wire::Clock { clock: stamp })?;
            bag.write("/kilobots/poses", "geometry_msgs/msg/PoseArray", t, &state::poses(sim, &header))?;
            bag.write("/kilobots/lights", "kilobot_msgs/msg/Lights", t, &state::lights(sim, tick))?;
            if sim.tick() % MARKERS_EVERY == 0 {
                bag.write("/kilobots/markers", "visualization_msgs/msg/MarkerArray", t, &state::markers(sim, &header))?;
            }
            if let Some((sensors, commands)) = readings {
                for ((s, c), [lt, nt, mt]) in sensors.iter().zip(commands).zip(&topics) {
                    bag.write(lt, "kilobot_msgs/msg/LightReading", t, &wire::LightReading { tick, light: s.light })?;
                    bag.write(
                        nt,
                        "kilobot_msgs/msg/Neighbours",
                        t,
                        &wire::Neighbours { tick, distances_mm: s.distances().to_vec() },
                    )?;
                    bag.write(
                        mt,
                        "kilobot_msgs/msg/MotorCommand",
                        t,
                        &wire::MotorCommand { tick, left: c.left, right: c.right },
                    )?;
                }
            }
            Ok(())
        };
    let mut keep = |r: io::Result<()>| {
        if let Err(e) = r
            && failure.is_none()
        {
            failure = Some(e);
        }
    };
    let mut on_tick =
        |sim: &kilobot_sim_node::Simulation,
         s: &[kilobot_controller_node::Sensors],
         c: &[kilobot_controller_node::MotorCommand]| { keep(emit(sim, Some((s, c)))) };
    let result = ev.evaluate_traced(swarm, seed, &mut on_tick, |_| {});
    drop(on_tick);
    result.map_err(io_err)?;
    match failure {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
