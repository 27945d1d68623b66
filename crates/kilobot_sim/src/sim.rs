//! The stepper: one evaluation of a swarm, tick by tick.

use crate::config::{ConfigError, FitnessConfig, SimConfig};
use crate::isa;
use crate::kernels::offer_nearest;
use crate::light::{Light, light_readings};
use crate::metrics::{EvaluationMetrics, MetricsConfig};
use crate::neighbours::NeighbourList;
use crate::physics::{self, Physics, Pose};
use crate::rng::{EvaluationSeed, Stream};
use kilobot_controller::{Controller, LUT_ROWS, MAX_MESSAGES, MotorCommand, Sensors, SituationIndex};
use rand::distr::Bernoulli;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use std::f64::consts::PI;
use std::ops::ControlFlow;

/// The robots could not be placed without overlaps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "could not place robot {placed} of {count} without overlap after {attempts} tries; use fewer robots or a larger arena"
)]
pub struct PlacementError {
    pub placed: usize,
    pub count: usize,
    pub attempts: usize,
}

/// The local performance P(k) = max_k * k^-alpha of row k (paper eq. 1b).
pub fn local_performance(row: usize, cfg: &FitnessConfig) -> f64 {
    cfg.max_k * (row as f64).powf(-cfg.alpha)
}

/// What one evaluation produced.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationOutcome {
    /// Individual fitness Fe of each robot (paper eq. 1a).
    pub fitness: Vec<f64>,
    /// Where the swarm ended up.
    pub metrics: EvaluationMetrics,
}

impl EvaluationOutcome {
    /// Group performance: the sum of the individual fitnesses.
    pub fn group_performance(&self) -> f64 {
        self.fitness.iter().sum()
    }
}

/// One simulated swarm, built once and reset for each evaluation.
///
/// Per tick the caller first calls [`Simulation::sense`] (the readings of
/// this tick; the fitness of this tick is scored from them), then
/// [`Simulation::step`] with one motor command per robot.
pub struct Simulation {
    cfg: SimConfig,
    metrics_cfg: MetricsConfig,
    index: SituationIndex,
    /// P(k) for k = 1..=10, at `performance[k]`.
    performance: [f64; LUT_ROWS + 1],
    /// Rows of earlier ticks are not scored ([`FitnessConfig::first_scored_tick`]).
    first_scored_tick: u64,
    physics: Box<dyn Physics>,
    /// Who may hear whom: every pair within the radio range, ascending.
    radio: NeighbourList,
    poses: Vec<Pose>,
    sensors: Vec<Sensors>,
    /// Each robot's noiseless light reading of this tick, and scratch room
    /// of the same length for [`light_readings`].
    light: Vec<f64>,
    light_args: Vec<f64>,
    /// Each robot's nearest squared distances heard this tick, ascending.
    heard: Vec<[f64; MAX_MESSAGES]>,
    rows: Vec<u8>,
    fitness: Vec<f64>,
    commands: Vec<MotorCommand>,
    transmitters: Vec<u32>,
    lights: Vec<Light>,
    tick: u64,
    sensed: bool,
    light_rng: Pcg64Mcg,
    /// Whether a light reading is noisy: `random_bool(light_probability)`'s
    /// distribution, built once instead of on every draw.
    light_noise: Bernoulli,
    distance_rng: Pcg64Mcg,
    comm_rng: Pcg64Mcg,
}

impl Simulation {
    /// Builds the world for `cfg`. The fitness is scored with `index`, the
    /// situation index of the experiment's setting, from the delivered readings.
    pub fn new(
        cfg: SimConfig,
        metrics_cfg: MetricsConfig,
        index: SituationIndex,
        fitness: FitnessConfig,
    ) -> Result<Simulation, ConfigError> {
        cfg.validate()?;
        metrics_cfg.validate().map_err(|e| e.within("metrics"))?;
        fitness.validate().map_err(|e| e.within("fitness"))?;
        let mut performance = [0.0; LUT_ROWS + 1];
        for (k, p) in performance.iter_mut().enumerate().skip(1) {
            *p = local_performance(k, &fitness);
        }
        let n = cfg.robots.count;
        let range_m = cfg.comm.range_mm / 1000.0;
        Ok(Simulation {
            physics: physics::backend(&cfg),
            radio: NeighbourList::new(cfg.arena.size_m, range_m, RADIO_SKIN * range_m, cfg.robots.radius_m, n),
            poses: vec![Pose::default(); n],
            sensors: vec![Sensors::alone(0.0); n],
            light: vec![0.0; n],
            light_args: vec![0.0; n],
            heard: vec![[f64::INFINITY; MAX_MESSAGES]; n],
            rows: vec![LUT_ROWS as u8; n],
            fitness: vec![0.0; n],
            commands: vec![MotorCommand::STOP; n],
            transmitters: vec![0; n],
            lights: Vec::with_capacity(cfg.scenario.light_count()),
            tick: 0,
            sensed: false,
            light_rng: Pcg64Mcg::seed_from_u64(0),
            light_noise: Bernoulli::new(cfg.noise.light_probability)
                .map_err(|_| ConfigError::new("noise.light_probability", "must be in [0, 1]"))?,
            distance_rng: Pcg64Mcg::seed_from_u64(0),
            comm_rng: Pcg64Mcg::seed_from_u64(0),
            first_scored_tick: fitness.first_scored_tick(cfg.ticks),
            cfg,
            metrics_cfg,
            index,
            performance,
        })
    }

    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Replaces the light scenario (validated like the config's); takes
    /// effect now, and for every later evaluation.
    pub fn set_scenario(&mut self, scenario: crate::Scenario) -> Result<(), ConfigError> {
        scenario.validate(self.cfg.arena.size_m, self.cfg.ticks).map_err(|e| e.within("scenario"))?;
        self.cfg.scenario = scenario;
        self.lights = Vec::with_capacity(self.cfg.scenario.light_count());
        self.update_lights();
        Ok(())
    }

    pub fn robot_count(&self) -> usize {
        self.poses.len()
    }

    /// Starts a new evaluation: random non-overlapping placement and headings,
    /// fitness zeroed, tick 0, noise streams reseeded from `seed`.
    pub fn reset(&mut self, seed: EvaluationSeed) -> Result<(), PlacementError> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed.stream(Stream::Placement));
        place(&mut self.poses, self.cfg.arena.size_m, self.cfg.robots.radius_m, &mut rng)?;
        self.physics.reset(&self.poses);
        self.radio.invalidate();
        self.light_rng = Pcg64Mcg::seed_from_u64(seed.stream(Stream::LightNoise));
        self.distance_rng = Pcg64Mcg::seed_from_u64(seed.stream(Stream::DistanceNoise));
        self.comm_rng = Pcg64Mcg::seed_from_u64(seed.stream(Stream::Comm));
        self.fitness.iter_mut().for_each(|f| *f = 0.0);
        self.tick = 0;
        self.sensed = false;
        self.update_lights();
        Ok(())
    }

    fn update_lights(&mut self) {
        self.cfg.scenario.lights_at(self.tick, self.cfg.ticks, &mut self.lights);
    }

    /// The readings of the current tick, computed once per tick; computing
    /// them scores this tick's fitness.
    pub fn sense(&mut self) -> &[Sensors] {
        if !self.sensed {
            self.compute_sensors();
            self.sensed = true;
        }
        &self.sensors
    }

    /// Applies one command per robot (clamped to `[0, 1]`, NaN as 0) and advances one tick.
    ///
    /// # Panics
    /// If `commands` does not hold exactly one command per robot.
    pub fn step(&mut self, commands: &[MotorCommand]) {
        assert_eq!(commands.len(), self.poses.len(), "one motor command per robot");
        self.sense();
        for (dst, src) in self.commands.iter_mut().zip(commands) {
            *dst = src.sanitized();
        }
        self.physics.step(&self.commands, &mut self.poses);
        self.tick += 1;
        self.sensed = false;
        self.update_lights();
    }

    /// Runs a whole evaluation (from the current state to `ticks`) with one
    /// controller per robot and returns the fitness and the end metrics.
    pub fn run<C: Controller>(&mut self, controllers: &mut [C]) -> EvaluationOutcome {
        self.run_observed(controllers, |_, _, _| ControlFlow::Continue(())).expect("a run that is never stopped ends")
    }

    /// As [`Simulation::run`], calling `observe(sim, readings, commands)`
    /// every tick, after the controllers answered and before the step: the
    /// one sense-control-step loop, for plain runs, recordings and snapshots.
    /// `observe` may stop the evaluation early (`ControlFlow::Break`), which
    /// gives `None`.
    pub fn run_observed<C: Controller>(
        &mut self,
        controllers: &mut [C],
        mut observe: impl FnMut(&Simulation, &[Sensors], &[MotorCommand]) -> ControlFlow<()>,
    ) -> Option<EvaluationOutcome> {
        assert_eq!(controllers.len(), self.poses.len(), "one controller per robot");
        let mut commands = vec![MotorCommand::STOP; controllers.len()];
        // A LUT controller under the fitness's own index would compute the
        // row the fitness pass has just computed from the same readings:
        // look its command up instead (the same command, bit for bit).
        let index = self.index;
        let by_row = |c: &C| c.as_lut().filter(|l| l.index == index).map(|l| l.lut.clone());
        let luts: Option<Vec<_>> = controllers.iter().map(by_row).collect();
        while self.tick < self.cfg.ticks {
            self.sense();
            match &luts {
                Some(luts) => {
                    for ((lut, &row), cmd) in luts.iter().zip(&self.rows).zip(commands.iter_mut()) {
                        *cmd = lut.row(row as usize);
                    }
                }
                None => {
                    for ((c, s), cmd) in controllers.iter_mut().zip(&self.sensors).zip(commands.iter_mut()) {
                        *cmd = c.step(s);
                    }
                }
            }
            if observe(self, &self.sensors, &commands).is_break() {
                return None;
            }
            self.step(&commands);
        }
        Some(self.outcome())
    }

    /// Fitness so far and the metrics of the current state.
    pub fn outcome(&self) -> EvaluationOutcome {
        EvaluationOutcome { fitness: self.fitness.clone(), metrics: self.metrics() }
    }

    pub fn metrics(&self) -> EvaluationMetrics {
        EvaluationMetrics::compute(&self.poses, &self.lights, self.index.task, &self.metrics_cfg, self.cfg.arena.size_m)
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The lights of the current tick.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// Accumulated individual fitness of each robot.
    pub fn fitness(&self) -> &[f64] {
        &self.fitness
    }

    /// The situation row (1..=10) of each robot at the last sensed tick.
    pub fn rows(&self) -> &[u8] {
        &self.rows
    }

    fn compute_sensors(&mut self) {
        isa::fastest!(compute_sensors_v3(self) else self.compute_sensors_in_passes())
    }

    /// [`Simulation::compute_sensors`]'s work, for both of its copies
    /// ([`crate::isa`]).
    #[inline(always)]
    fn compute_sensors_in_passes(&mut self) {
        let Simulation {
            cfg,
            radio,
            poses,
            sensors,
            light,
            light_args,
            heard,
            rows,
            fitness,
            transmitters,
            lights,
            index,
            performance,
            light_noise,
            ..
        } = self;
        // Slices, not the vectors: their pointers and lengths then stay in
        // registers through the loops below instead of being reloaded after
        // every store.
        let (poses, heard, sensors) = (poses.as_slice(), heard.as_mut_slice(), sensors.as_mut_slice());
        let scored = self.tick >= self.first_scored_tick;
        let range_m = cfg.comm.range_mm / 1000.0;
        let range2 = range_m * range_m;
        radio.update(poses);
        if cfg.comm.conflicts {
            for (i, p) in poses.iter().enumerate() {
                transmitters[i] = radio.of(i).iter().map(|&j| u32::from(dist2(p, &poses[j as usize]) <= range2)).sum();
            }
        }
        let noise = &cfg.noise;
        // In passes over all robots, each a short loop without the others'
        // branches and dependencies in it. Every noise stream is still drawn
        // robot by robot in ascending order, so the passes change nothing
        // but the speed.
        light_readings(poses, lights, &cfg.light, light, light_args);
        let a = noise.light_amplitude;
        // Each stream's state in a local for its pass (kept in registers,
        // not stored back after every draw), put back after it.
        let mut rng = self.light_rng.clone();
        let light_noise = *light_noise;
        for (s, &r) in sensors.iter_mut().zip(light.iter()) {
            let r = if rng.sample(light_noise) { (r + rng.random_range(-a..=a)).clamp(0.0, 1.0) } else { r };
            *s = Sensors::alone(r);
        }
        self.light_rng = rng;
        let (drop_p, conflicts, cap) = (cfg.comm.drop_probability, cfg.comm.conflicts, cfg.comm.max_messages);
        if drop_p == 0.0 && !conflicts {
            // Every message gets through: each robot hears the nearest `cap`
            // in range, whoever is asked first. Each pair is measured once
            // and offered to both robots; the nearest `cap` of a robot do
            // not depend on the order they are offered in, so this equals
            // the robot-by-robot loop below bit for bit. Every robot keeps its
            // nearest MAX_MESSAGES (a constant: the insertion is a branch-free
            // merge), of which the first `cap` are its nearest `cap`.
            heard.iter_mut().for_each(|h| *h = [f64::INFINITY; MAX_MESSAGES]);
            for &(i, j) in radio.pairs() {
                let (i, j) = (i as usize, j as usize);
                // Out of range is offered as infinitely far, which changes
                // nothing: no branch on a distance test whose outcome is a
                // coin toss (the list reaches 1.4 ranges).
                let d2 = dist2(&poses[i], &poses[j]);
                let d2 = if d2 > range2 { f64::INFINITY } else { d2 };
                offer_nearest(&mut heard[i], d2);
                offer_nearest(&mut heard[j], d2);
            }
        } else {
            let comm_rng = &mut self.comm_rng;
            for (i, p) in poses.iter().enumerate() {
                // The nearest `cap` messages that get through; senders are
                // considered in ascending index order, each drawing its
                // chances from the stream in that order.
                let h = &mut heard[i];
                *h = [f64::INFINITY; MAX_MESSAGES];
                for &j in radio.of(i) {
                    let j = j as usize;
                    let d2 = dist2(p, &poses[j]);
                    if d2 > range2 || d2 >= h[cap - 1] {
                        // Out of range, or farther than all `cap` already heard: it
                        // would not be among the nearest whether or not it got through.
                        continue;
                    }
                    if drop_p > 0.0 && comm_rng.random_bool(drop_p) {
                        continue;
                    }
                    if conflicts && !comm_rng.random_bool(1.0 / (transmitters[j] as f64 + 1.0)) {
                        continue;
                    }
                    offer_nearest(h, d2);
                }
            }
        }
        let (sigma, range_mm) = (noise.distance_sigma_mm, cfg.comm.range_mm);
        let mut rng = self.distance_rng.clone();
        for (s, h) in sensors.iter_mut().zip(heard.iter()) {
            // The heard ones: the finite squared distances, before the unfilled
            // (infinite) slots (`<` is one comparison, `is_finite` several).
            for &d2 in h[..cap].iter().take_while(|&&d| d < f64::INFINITY) {
                let noise_mm: f64 = rng.sample(StandardNormal);
                s.push_distance((d2.sqrt() * 1000.0 + sigma * noise_mm).clamp(0.0, range_mm));
            }
        }
        self.distance_rng = rng;
        let row_of = index.row_fn();
        for ((s, row), f) in sensors.iter().zip(rows.iter_mut()).zip(fitness.iter_mut()) {
            let r = row_of(s);
            *row = r as u8;
            if scored {
                *f += performance[r];
            }
        }
    }
}

isa::v3_copy!(fn compute_sensors_v3(sim: &mut Simulation) = Simulation::compute_sensors_in_passes);

/// The radio list's skin as a share of the range: candidates out to 1.4
/// ranges, rebuilt after a robot moves a fifth of a range (20 mm, twenty
/// ticks at full speed, at the paper's 100 mm). Measured at 50 robots: 0.4
/// beat 0.2 by 1% and 0.8 by 1% (interleaved runs).
const RADIO_SKIN: f64 = 0.4;

fn dist2(a: &Pose, b: &Pose) -> f64 {
    let (dx, dy) = (a.x - b.x, a.y - b.y);
    dx * dx + dy * dy
}

/// Random sequential placement: uniform positions inside the walls, uniform
/// headings, a position redrawn while it overlaps an earlier robot.
fn place(poses: &mut [Pose], arena_m: f64, radius: f64, rng: &mut Pcg64Mcg) -> Result<(), PlacementError> {
    const ATTEMPTS_PER_ROBOT: usize = 100_000;
    let count = poses.len();
    let lim = arena_m / 2.0 - radius;
    let min2 = (2.0 * radius) * (2.0 * radius);
    let cell = 2.0 * radius;
    // Cells at least a diameter wide, so that the 3x3 cells around a spot
    // hold every robot it could overlap; at most 4096 a side, so that a huge
    // arena costs no more memory (wider cells find the same overlaps).
    let dim = ((arena_m / cell).floor() as usize).clamp(1, 4096);
    let cell_of = |v: f64| (((v + arena_m / 2.0) / arena_m * dim as f64).floor().max(0.0) as usize).min(dim - 1);
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); dim * dim];
    for placed in 0..count {
        let mut attempts = 0;
        loop {
            if attempts == ATTEMPTS_PER_ROBOT {
                return Err(PlacementError { placed, count, attempts });
            }
            attempts += 1;
            let x = rng.random_range(-lim..=lim);
            let y = rng.random_range(-lim..=lim);
            let (cx, cy) = (cell_of(x), cell_of(y));
            let overlaps = (cy.saturating_sub(1)..=(cy + 1).min(dim - 1)).any(|gy| {
                (cx.saturating_sub(1)..=(cx + 1).min(dim - 1)).any(|gx| {
                    cells[gy * dim + gx].iter().any(|&j| {
                        let (dx, dy) = (poses[j].x - x, poses[j].y - y);
                        dx * dx + dy * dy < min2
                    })
                })
            });
            if !overlaps {
                poses[placed] = Pose { x, y, theta: rng.random_range(-PI..PI) };
                cells[cy * dim + cx].push(placed);
                break;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_controller::{DistanceAggregate, GENOME_LEN, LightTerm, Lut, LutController, Task};

    /// The situation index of setting NDM under posP (MODEL.md §5's defaults).
    fn ndm_index(cfg: &SimConfig) -> SituationIndex {
        SituationIndex {
            task: Task::Positive,
            light: LightTerm::Normalised,
            distance: DistanceAggregate::Mean,
            range_mm: cfg.comm.range_mm,
            alone: kilobot_controller::Alone::Worst,
            negative_light: kilobot_controller::NegativeLight::Inverse,
            lowest_value: 0.0,
        }
    }

    /// `count` copies of one LUT controller with uniform random genes drawn from `seed`.
    fn one_random_lut_for_all(index: SituationIndex, count: usize, seed: u64) -> Vec<LutController> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let genes: Vec<f64> = (0..GENOME_LEN).map(|_| rng.random()).collect();
        vec![LutController::new(Lut::from_genes(&genes).unwrap(), index); count]
    }

    fn paper_metrics() -> MetricsConfig {
        MetricsConfig { near_light_m: 0.2, far_light_m: 0.4, cluster_link_m: 0.1 }
    }

    /// The radio's neighbour list changes speed, never results: readings,
    /// rows and fitness equal those of an all-pairs radio bit for bit, with
    /// the conflict model and message loss drawing from the radio stream.
    #[test]
    fn radio_list_equals_an_all_pairs_radio() {
        let mut cfg = SimConfig::paper_for_tests(80);
        cfg.ticks = 1500;
        cfg.comm.conflicts = true;
        cfg.comm.drop_probability = 0.1;
        let index = ndm_index(&cfg);
        let fitness = FitnessConfig::PAPER;
        let metrics = paper_metrics();
        let build = || Simulation::new(cfg.clone(), metrics.clone(), index, fitness.clone()).unwrap();
        let (mut fast, mut all_pairs) = (build(), build());
        // A skin wider than the arena: every pair listed, never rebuilt.
        all_pairs.radio =
            NeighbourList::new(1.0, cfg.comm.range_mm / 1000.0, 10.0, cfg.robots.radius_m, cfg.robots.count);
        let seed = EvaluationSeed { trial_seed: 4, index: 2 };
        fast.reset(seed).unwrap();
        all_pairs.reset(seed).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let mut controllers: Vec<LutController> = (0..cfg.robots.count)
            .map(|_| {
                let genes: Vec<f64> = (0..GENOME_LEN).map(|_| rng.random()).collect();
                LutController::new(Lut::from_genes(&genes).unwrap(), index)
            })
            .collect();
        let mut commands = vec![MotorCommand::STOP; cfg.robots.count];
        let mut heard = 0;
        while fast.tick() < cfg.ticks {
            let tick = fast.tick();
            assert_eq!(fast.sense(), all_pairs.sense(), "tick {tick}");
            heard += fast.sense().iter().map(|s| s.distances().len()).sum::<usize>();
            for ((c, s), cmd) in controllers.iter_mut().zip(fast.sense()).zip(commands.iter_mut()) {
                *cmd = c.step(s);
            }
            fast.step(&commands);
            all_pairs.step(&commands);
        }
        assert_eq!(fast.fitness(), all_pairs.fitness());
        assert!(heard > 10 * cfg.ticks as usize, "the robots must hear each other ({heard} messages)");
        let builds = fast.radio.builds;
        assert!(builds > 3 && builds < cfg.ticks / 2, "the list must be rebuilt, but not every tick ({builds})");
    }

    /// With every message getting through, the radio measures each pair once
    /// and offers it to both robots; that must equal the robot-by-robot loop
    /// of the lossy radio bit for bit. A loss probability too small to ever
    /// draw a loss sends the same world through the robot-by-robot loop.
    #[test]
    fn the_pair_radio_equals_the_robot_by_robot_radio() {
        // Both the Kilobot's 4 messages and a smaller receive buffer.
        for cap in [MAX_MESSAGES, 2] {
            let mut cfg = SimConfig::paper_for_tests(80);
            cfg.ticks = 1500;
            cfg.comm.max_messages = cap;
            let index = ndm_index(&cfg);
            let build = |drop_probability| {
                let mut cfg = cfg.clone();
                cfg.comm.drop_probability = drop_probability;
                Simulation::new(cfg, paper_metrics(), index, FitnessConfig::PAPER).unwrap()
            };
            let (mut pairs, mut one_by_one) = (build(0.0), build(1e-300));
            let seed = EvaluationSeed { trial_seed: 3, index: 1 };
            pairs.reset(seed).unwrap();
            one_by_one.reset(seed).unwrap();
            // One LUT for all: a crowd forms, so robots hear more than `cap` in range.
            let mut controllers = one_random_lut_for_all(index, cfg.robots.count, 8);
            let mut commands = vec![MotorCommand::STOP; cfg.robots.count];
            let mut full = 0;
            while pairs.tick() < cfg.ticks {
                let tick = pairs.tick();
                assert_eq!(pairs.sense(), one_by_one.sense(), "cap {cap}, tick {tick}");
                full += pairs.sense().iter().filter(|s| s.distances().len() == cap).count();
                for ((c, s), cmd) in controllers.iter_mut().zip(pairs.sense()).zip(commands.iter_mut()) {
                    *cmd = c.step(s);
                }
                pairs.step(&commands);
                one_by_one.step(&commands);
            }
            assert_eq!(pairs.fitness(), one_by_one.fitness(), "cap {cap}");
            assert!(full > 1000, "robots must often hear the full {cap} messages ({full} times)");
        }
    }

    /// Every reading, pose and fitness as bits, for comparisons where 0 and
    /// -0 (or two NaNs) must not pass for each other.
    fn bits(sim: &mut Simulation) -> Vec<u64> {
        let mut b: Vec<u64> = sim
            .sense()
            .iter()
            .flat_map(|s| [s.light].into_iter().chain(s.distances().iter().copied()))
            .map(f64::to_bits)
            .collect();
        b.extend(sim.poses().iter().flat_map(|p| [p.x, p.y, p.theta]).map(f64::to_bits));
        b.extend(sim.fitness().iter().map(|f| f.to_bits()));
        b
    }

    /// The hot loops' copies for x86-64-v3 ([`crate::isa`]) compute what the
    /// baseline's compute, bit for bit, in setups that reach every copied
    /// loop: the pair radio and the robot-by-robot one (conflicts, loss, a
    /// smaller receive buffer), the light with and without its orientation
    /// factor, neighbour lists built from all pairs (up to 64 robots) and
    /// from the grid, crowds pushed apart, and wheels fast enough that the
    /// drive's libm fallback turns them.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_x86_64_v3_loops_equal_the_baseline_s() {
        if !isa::has_v3() {
            // No second copy runs on this CPU, so there is nothing to
            // compare: skip, saying so, unless KILOBOTS_NO_SKIP (CI) is set.
            let what =
                "this CPU lacks x86-64-v3 (AVX2, FMA, BMI1/2, LZCNT, POPCNT): there is no second copy to compare";
            let strict = std::env::var_os("KILOBOTS_NO_SKIP").is_some_and(|v| !v.is_empty() && v != "0");
            assert!(!strict, "{what}; KILOBOTS_NO_SKIP is set, so this is a failure, not a skip");
            use std::io::Write;
            let _ = writeln!(std::io::stderr().lock(), "skipped: the_x86_64_v3_loops_equal_the_baseline_s: {what}");
            return;
        }
        type Setup = (usize, fn(&mut SimConfig));
        let setups: [Setup; 4] = [
            (50, |_| {}),
            (80, |c| {
                c.comm.conflicts = true;
                c.comm.drop_probability = 0.1;
            }),
            (150, |c| {
                c.light.orientation_factor = true;
                c.comm.max_messages = 2;
            }),
            (40, |c| c.robots.max_speed_m_s *= 50.0),
        ];
        for (n, setup) in setups {
            let mut cfg = SimConfig::paper_for_tests(n);
            cfg.ticks = 600;
            setup(&mut cfg);
            let index = ndm_index(&cfg);
            let build = || Simulation::new(cfg.clone(), paper_metrics(), index, FitnessConfig::PAPER).unwrap();
            let (mut baseline, mut v3) = (build(), build());
            let seed = EvaluationSeed { trial_seed: 6, index: 3 };
            baseline.reset(seed).unwrap();
            v3.reset(seed).unwrap();
            // One LUT for all: a crowd forms, so robots touch and hear many.
            let mut controllers = one_random_lut_for_all(index, n, 2);
            let mut commands = vec![MotorCommand::STOP; n];
            while v3.tick() < cfg.ticks {
                let tick = v3.tick();
                isa::baseline_only(true);
                let expected = bits(&mut baseline);
                isa::baseline_only(false);
                assert!(expected == bits(&mut v3), "{n} robots, tick {tick}: the copies differ");
                for ((c, s), cmd) in controllers.iter_mut().zip(v3.sense()).zip(commands.iter_mut()) {
                    *cmd = c.step(s);
                }
                isa::baseline_only(true);
                baseline.step(&commands);
                isa::baseline_only(false);
                v3.step(&commands);
            }
            assert_eq!(baseline.outcome(), v3.outcome(), "{n} robots");
        }
    }

    /// A sorted insertion keeping `heard[..cap]` the nearest `cap` offered
    /// so far: what `offer_nearest` must equal.
    fn offer(heard: &mut [f64; MAX_MESSAGES], cap: usize, d2: f64) {
        if d2 >= heard[cap - 1] {
            return;
        }
        let mut slot = cap - 1;
        while slot > 0 && heard[slot - 1] > d2 {
            heard[slot] = heard[slot - 1];
            slot -= 1;
        }
        heard[slot] = d2;
    }

    /// The branch-free merge keeps the same nearest four, in the same
    /// slots, as the insertion, for offers with ties, repeats and
    /// infinitely far ones (the radio's out-of-range pairs); and its first
    /// `cap` slots are the insertion's for a smaller receive buffer.
    #[test]
    fn the_branch_free_merge_equals_the_insertion() {
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        for cap in (1..=MAX_MESSAGES).rev() {
            for _ in 0..2000 {
                let (mut merged, mut inserted) = ([f64::INFINITY; MAX_MESSAGES], [f64::INFINITY; MAX_MESSAGES]);
                for _ in 0..rng.random_range(0..12) {
                    // Few distinct values, so that ties are common.
                    let d2 = match rng.random_range(0..7_u8) {
                        6 => f64::INFINITY,
                        k => f64::from(k) * 0.001,
                    };
                    offer_nearest(&mut merged, d2);
                    offer(&mut inserted, cap, d2);
                    if cap == MAX_MESSAGES {
                        assert_eq!(merged.map(f64::to_bits), inserted.map(f64::to_bits));
                    }
                    let first = |h: &[f64; MAX_MESSAGES]| h[..cap].iter().map(|d| d.to_bits()).collect::<Vec<_>>();
                    assert_eq!(first(&merged), first(&inserted), "cap {cap}");
                }
            }
        }
    }

    /// A LUT controller gets its command looked up from the fitness's row;
    /// the same LUT behind a controller that does not say it is one is
    /// stepped. Both must give the same evaluation bit for bit.
    #[test]
    fn looking_the_lut_command_up_equals_stepping_the_controller() {
        struct Opaque(LutController);
        impl Controller for Opaque {
            fn step(&mut self, sensors: &Sensors) -> MotorCommand {
                self.0.step(sensors)
            }
        }
        let mut cfg = SimConfig::paper_for_tests(40);
        cfg.ticks = 800;
        let index = ndm_index(&cfg);
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        let luts: Vec<LutController> = (0..cfg.robots.count)
            .map(|_| {
                let genes: Vec<f64> = (0..GENOME_LEN).map(|_| rng.random()).collect();
                LutController::new(Lut::from_genes(&genes).unwrap(), index)
            })
            .collect();
        let seed = EvaluationSeed { trial_seed: 2, index: 5 };
        let run = |controllers: &mut [Box<dyn Controller>]| {
            let mut sim = Simulation::new(cfg.clone(), paper_metrics(), index, FitnessConfig::PAPER).unwrap();
            sim.reset(seed).unwrap();
            let outcome = sim.run(controllers);
            (outcome, sim.poses().to_vec())
        };
        let mut looked_up: Vec<Box<dyn Controller>> =
            luts.iter().map(|c| Box::new(c.clone()) as Box<dyn Controller>).collect();
        let mut stepped: Vec<Box<dyn Controller>> =
            luts.iter().map(|c| Box::new(Opaque(c.clone())) as Box<dyn Controller>).collect();
        assert!(looked_up[0].as_lut().is_some() && stepped[0].as_lut().is_none());
        assert_eq!(run(&mut looked_up), run(&mut stepped));
        // A LUT controller under another index must be stepped, not looked up.
        let other = SituationIndex { light: LightTerm::Original, ..index };
        let mut mixed: Vec<Box<dyn Controller>> =
            luts.iter().map(|c| Box::new(LutController::new(c.lut.clone(), other)) as Box<dyn Controller>).collect();
        let mut mixed_opaque: Vec<Box<dyn Controller>> = luts
            .iter()
            .map(|c| Box::new(Opaque(LutController::new(c.lut.clone(), other))) as Box<dyn Controller>)
            .collect();
        let (a, b) = (run(&mut mixed), run(&mut mixed_opaque));
        assert_eq!(a, b);
        assert_ne!(a, run(&mut looked_up), "the other index must drive differently");
    }

    /// `scored_share` only decides which ticks count: the robots move the
    /// same, and the fitness is the sum of P(row) over the last ticks alone.
    #[test]
    fn a_scored_share_scores_the_last_ticks_and_changes_nothing_else() {
        let mut cfg = SimConfig::paper_for_tests(30);
        cfg.ticks = 600;
        let index = ndm_index(&cfg);
        let metrics = paper_metrics();
        let late = FitnessConfig { scored_share: 0.25, ..FitnessConfig::PAPER };
        assert_eq!(late.first_scored_tick(cfg.ticks), 450);
        let mut all = Simulation::new(cfg.clone(), metrics.clone(), index, FitnessConfig::PAPER).unwrap();
        let mut last = Simulation::new(cfg.clone(), metrics, index, late).unwrap();
        let seed = EvaluationSeed { trial_seed: 9, index: 0 };
        all.reset(seed).unwrap();
        last.reset(seed).unwrap();
        let mut controllers = one_random_lut_for_all(index, cfg.robots.count, 2);
        let mut commands = vec![MotorCommand::STOP; cfg.robots.count];
        let mut expected = vec![0.0; cfg.robots.count];
        while all.tick() < cfg.ticks {
            let tick = all.tick();
            assert_eq!(all.sense(), last.sense(), "tick {tick}");
            if tick >= 450 {
                for (e, &r) in expected.iter_mut().zip(all.rows()) {
                    *e += all.performance[r as usize];
                }
            }
            for ((c, s), cmd) in controllers.iter_mut().zip(all.sense()).zip(commands.iter_mut()) {
                *cmd = c.step(s);
            }
            all.step(&commands);
            last.step(&commands);
        }
        assert_eq!(all.poses(), last.poses());
        assert_eq!(last.fitness(), &expected[..]);
        assert!(all.fitness().iter().zip(&expected).all(|(a, e)| a > e), "the whole evaluation scores more");
    }

    #[test]
    fn the_first_scored_tick_keeps_at_least_the_last_tick() {
        let share = |scored_share| FitnessConfig { scored_share, ..FitnessConfig::PAPER };
        assert_eq!(share(1.0).first_scored_tick(5000), 0);
        assert_eq!(share(0.6).first_scored_tick(5000), 2000);
        assert_eq!(share(0.6).first_scored_tick(5001), 2000);
        assert_eq!(share(1e-9).first_scored_tick(5000), 4999);
        assert!(share(0.0).validate().unwrap_err().to_string().contains("scored_share"));
        assert!(share(1.5).validate().is_err());
        assert!(share(f64::NAN).validate().is_err());
    }

    #[test]
    fn local_performance_is_the_power_law() {
        let cfg = FitnessConfig::PAPER;
        assert_eq!(local_performance(1, &cfg), 20.0);
        assert_eq!(local_performance(2, &cfg), 2.5);
        assert!((local_performance(10, &cfg) - 0.02).abs() < 1e-12);
        let flat = FitnessConfig { alpha: 0.0, ..FitnessConfig::PAPER };
        assert_eq!(local_performance(7, &flat), 20.0);
    }
}
