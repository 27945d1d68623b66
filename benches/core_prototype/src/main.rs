//! A prototype of another design for the core's inner loop (the sensing of
//! a tick and the kinematic step), measured against today's core
//! (`kilobot_sim::Simulation`) on the same worlds, placements and LUTs.
//!
//! The design:
//! - robots in structure-of-arrays: `x`, `y` and the heading as a unit
//!   vector (`c`, `s`), no angle to wrap; every per-robot pass is a loop over
//!   plain `f64` slices that the compiler vectorises;
//! - the light's `exp` as a branch-free polynomial in that loop, not a call
//!   into libm per robot;
//! - counter-based noise: every draw is a function of (evaluation seed,
//!   purpose, tick, robot, slot), SplitMix64's finaliser over a counter, so
//!   no draw depends on the order in which robots are visited and the light
//!   noise is a select, not a branch; the Gaussian is the ziggurat of
//!   `rand_distr` fed from that counter;
//! - the row index, the fitness and the LUT lookup in one pass over the
//!   arrays, the motor command kept as (v, w).
//!
//! The arithmetic of a pair, a merge or a turn is the core's own
//! (`kilobot_sim::kernels`); the layout and the loops around it are new.
//!
//! What it leaves out: message loss and the conflict model (off in every
//! preset), the orientation factor of the light (off by default), posN,
//! rapier2d. It checks, on the first placement, that its rows are the ones
//! `SituationIndex::row` gives for its readings, and it prints the end
//! metrics of both cores over the same 40 placements, so that a faster
//! wrong model cannot pass for a faster core.
//!
//!     cargo run --release -p core_prototype -- [ROBOTS...] [--runs N]
//!     cargo run --release -p core_prototype -- [ROBOTS...] --phases
//!     cargo run --release -p core_prototype -- [ROBOTS...] --without-distance-noise
//!
//! ROBOTS defaults to 50 500 5000 (exp1a NDM at the paper's density, random
//! LUTs, one per robot). The first form prints one line per run, then per
//! size the medians and the ratio prototype / today's core (robot-ticks per
//! second of wall time, one thread, evaluations after placement; the two
//! alternate, and which goes first swaps every round). `--phases` prints
//! where the prototype's time goes. `--without-distance-noise` skips the
//! Gaussian draw of every distance: not the model, but a bound on what any
//! cheaper generator could give. BENCHMARKS.md ("A core of another design")
//! has the figures and what was decided from them.

use kilobot_controller::{GENOME_LEN, LUT_ROWS, Lut, LutController, MAX_MESSAGES, Sensors, SituationIndex, Task};
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_sim::kernels::{cos_sin_series, offer_nearest, separation};
use kilobot_sim::{EvaluationMetrics, EvaluationSeed, Light, Pose, Stream, local_performance};
use rand::{Rng, RngCore, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use std::time::Instant;

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// SplitMix64 from a given state: the generator behind each counter-based
/// draw that needs more than one word (the ziggurat's rare retries).
struct SplitMix(u64);

impl RngCore for SplitMix {
    #[inline(always)]
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix(self.0)
    }
    #[inline(always)]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
    }
}

/// exp(x) for x <= 0 without a branch: x = k ln2 + r, |r| <= ln2 / 2,
/// exp(r) by its Taylor series to r^13 (relative error below 1e-17 there),
/// times 2^k built in the exponent bits. Below -700 it gives about 1e-304
/// (the light's arguments are above -30 in a 10 m arena).
#[inline(always)]
fn exp_neg(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer, held in the low bits.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let x = if x < -700.0 { -700.0 } else { x };
    let t = x * LOG2E + ROUND;
    let k_bits = t.to_bits();
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0;
    for d in
        [479_001_600.0, 39_916_800.0, 3_628_800.0, 362_880.0, 40_320.0, 5040.0, 720.0, 120.0, 24.0, 6.0, 2.0, 1.0, 1.0]
    {
        p = p * r + 1.0 / d;
    }
    // 2^k: k (two's complement in the low 32 bits) plus the bias, in the exponent.
    let scale = f64::from_bits(((k_bits as i64 as i32 as i64 + 1023) as u64) << 52);
    p * scale
}

/// A Verlet list in structure-of-arrays: every pair (i < j) within
/// `cutoff + skin` at the last build, kept until a robot has moved half the skin.
struct Verlet {
    listed2: f64,
    slack2: f64,
    arena: f64,
    pairs: Vec<(u32, u32)>,
    bx: Vec<f64>,
    by: Vec<f64>,
    valid: bool,
    /// The build's grid: robots sorted by cell (`order`), cell c's robots
    /// at `order[first[c]..first[c + 1]]`.
    dim: usize,
    first: Vec<u32>,
    order: Vec<u32>,
    cell_of: Vec<u32>,
}

impl Verlet {
    fn new(arena: f64, cutoff: f64, skin: f64) -> Verlet {
        let listed = cutoff + skin;
        let dim = ((arena / listed).floor() as usize).clamp(1, 1024);
        Verlet {
            listed2: listed * listed,
            slack2: (skin / 2.0) * (skin / 2.0),
            arena,
            pairs: Vec::new(),
            bx: Vec::new(),
            by: Vec::new(),
            valid: false,
            dim,
            first: vec![0; dim * dim + 1],
            order: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    #[inline(always)]
    fn moved(&self, x: &[f64], y: &[f64]) -> bool {
        let mut far = false;
        for ((&x, &y), (&bx, &by)) in x.iter().zip(y).zip(self.bx.iter().zip(&self.by)) {
            let (dx, dy) = (x - bx, y - by);
            far |= dx * dx + dy * dy > self.slack2;
        }
        far
    }

    #[inline(always)]
    fn update(&mut self, x: &[f64], y: &[f64]) {
        if !self.valid || self.moved(x, y) {
            self.rebuild(x, y);
        }
    }

    #[inline(always)]
    fn rebuild(&mut self, x: &[f64], y: &[f64]) {
        let n = x.len();
        self.bx.clear();
        self.bx.extend_from_slice(x);
        self.by.clear();
        self.by.extend_from_slice(y);
        self.pairs.clear();
        self.valid = true;
        if n <= 64 {
            for i in 0..n {
                for j in i + 1..n {
                    let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                    if dx * dx + dy * dy <= self.listed2 {
                        self.pairs.push((i as u32, j as u32));
                    }
                }
            }
            return;
        }
        let dim = self.dim;
        let to_cell = |v: f64| ((((v / self.arena) + 0.5) * dim as f64) as usize).min(dim - 1);
        self.cell_of.clear();
        self.cell_of.extend(x.iter().zip(y).map(|(&x, &y)| (to_cell(y) * dim + to_cell(x)) as u32));
        self.first.iter_mut().for_each(|f| *f = 0);
        for &c in &self.cell_of {
            self.first[c as usize + 1] += 1;
        }
        for c in 1..self.first.len() {
            self.first[c] += self.first[c - 1];
        }
        self.order.resize(n, 0);
        let mut next = self.first.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.order[next[c as usize] as usize] = i as u32;
            next[c as usize] += 1;
        }
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let (cx, cy) = (c % dim, c / dim);
            for gy in cy.saturating_sub(1)..=(cy + 1).min(dim - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(dim - 1) {
                    let g = gy * dim + gx;
                    for &j in &self.order[self.first[g] as usize..self.first[g + 1] as usize] {
                        let (dx, dy) = (x[j as usize] - x[i], y[j as usize] - y[i]);
                        if j as usize > i && dx * dx + dy * dy <= self.listed2 {
                            self.pairs.push((i as u32, j));
                        }
                    }
                }
            }
        }
    }
}

/// One swarm in the prototype's layout.
struct Soa {
    // The world, from the experiment's config.
    half: f64,
    radius: f64,
    range2: f64,
    range_mm: f64,
    cap: usize,
    height2: f64,
    /// -2 / I: the light's exponent per metre of 3-D distance.
    per_m: f64,
    /// A reading is noisy when the low 32 bits of its draw are below this.
    noisy_below: u64,
    amplitude: f64,
    sigma_mm: f64,
    max_speed: f64,
    inv_wheelbase: f64,
    dt: f64,
    passes: usize,
    /// posP's light term is `light_scale * (1 - r)`; the distance term of
    /// a robot that hears nobody is `alone`; `mean` or sum.
    light_scale: f64,
    alone: f64,
    mean: bool,
    p_max: f64,
    performance: [f64; LUT_ROWS + 1],
    ticks: u64,
    lights: Vec<Light>,
    // The state.
    x: Vec<f64>,
    y: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
    light: Vec<f64>,
    heard: Vec<[f64; MAX_MESSAGES]>,
    /// Each robot's delivered distances (mm), the first `heard_count` valid.
    distances: Vec<[f64; MAX_MESSAGES]>,
    heard_count: Vec<u8>,
    rows: Vec<u8>,
    fitness: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    genes: Vec<[f64; GENOME_LEN]>,
    radio: Verlet,
    contacts: Verlet,
    light_key: u64,
    distance_key: u64,
    tick: u64,
    /// False only for `--without-distance-noise`: a bound, not the model.
    distance_noise: bool,
}

impl Soa {
    fn new(cfg: &ExperimentConfig, index: &SituationIndex, luts: &[Lut]) -> Soa {
        assert_eq!(index.task, Task::Positive, "the prototype implements posP only");
        assert!(!cfg.sim.comm.conflicts && cfg.sim.comm.drop_probability == 0.0, "no message loss in the prototype");
        assert!(!cfg.sim.light.orientation_factor && cfg.sim.physics.substeps == 1);
        let sim = &cfg.sim;
        let n = sim.robots.count;
        let range_m = sim.comm.range_mm / 1000.0;
        let r = sim.robots.radius_m;
        let mut performance = [0.0; LUT_ROWS + 1];
        for (k, p) in performance.iter_mut().enumerate().skip(1) {
            *p = local_performance(k, &cfg.fitness);
        }
        let probe = Sensors::alone(1.0);
        let lights = {
            let mut l = Vec::new();
            sim.scenario.lights_at(0, sim.ticks, &mut l);
            l
        };
        Soa {
            half: sim.arena.size_m / 2.0,
            radius: r,
            range2: range_m * range_m,
            range_mm: sim.comm.range_mm,
            cap: sim.comm.max_messages,
            height2: sim.light.height_m * sim.light.height_m,
            per_m: -2.0 / sim.light.intensity,
            noisy_below: (sim.noise.light_probability * 4_294_967_296.0) as u64,
            amplitude: sim.noise.light_amplitude,
            sigma_mm: sim.noise.distance_sigma_mm,
            max_speed: sim.robots.max_speed_m_s,
            inv_wheelbase: 1.0 / sim.robots.wheelbase_m,
            dt: sim.tick_s,
            passes: sim.physics.solver_iterations,
            // The index at a full reading with nobody heard is the alone term.
            alone: index.value(&probe),
            light_scale: index.value(&Sensors::alone(0.0)) - index.value(&probe),
            mean: index.distance == kilobot_controller::DistanceAggregate::Mean,
            p_max: index.max_value(),
            performance,
            ticks: sim.ticks,
            lights,
            x: vec![0.0; n],
            y: vec![0.0; n],
            c: vec![0.0; n],
            s: vec![0.0; n],
            light: vec![0.0; n],
            heard: vec![[f64::INFINITY; MAX_MESSAGES]; n],
            distances: vec![[0.0; MAX_MESSAGES]; n],
            heard_count: vec![0; n],
            rows: vec![0; n],
            fitness: vec![0.0; n],
            v: vec![0.0; n],
            w: vec![0.0; n],
            genes: luts.iter().map(|l| *l.genes()).collect(),
            radio: Verlet::new(sim.arena.size_m, range_m, 0.4 * range_m),
            contacts: Verlet::new(sim.arena.size_m, 2.0 * r, 2.0 * r),
            light_key: 0,
            distance_key: 0,
            tick: 0,
            distance_noise: true,
        }
    }

    /// Starts an evaluation from the given placement.
    fn reset(&mut self, poses: &[Pose], seed: EvaluationSeed) {
        for (i, p) in poses.iter().enumerate() {
            (self.x[i], self.y[i], self.c[i], self.s[i]) = (p.x, p.y, p.theta.cos(), p.theta.sin());
        }
        self.fitness.iter_mut().for_each(|f| *f = 0.0);
        self.radio.valid = false;
        self.contacts.valid = false;
        self.light_key = seed.stream(Stream::LightNoise);
        self.distance_key = seed.stream(Stream::DistanceNoise);
        self.tick = 0;
    }

    fn poses(&self) -> Vec<Pose> {
        (0..self.x.len()).map(|i| Pose { x: self.x[i], y: self.y[i], theta: self.s[i].atan2(self.c[i]) }).collect()
    }

    /// A whole evaluation, with the x86-64-v3 copy where the CPU has it.
    fn run(&mut self, check_rows: Option<&SituationIndex>) {
        #[cfg(target_arch = "x86_64")]
        if check_rows.is_none() && std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the features the copy is compiled for.
            unsafe { run_v3(self) };
            return;
        }
        while self.tick < self.ticks {
            self.tick_now();
            if let Some(index) = check_rows {
                self.check_rows(index);
            }
        }
    }

    #[inline(always)]
    fn run_now(&mut self) {
        while self.tick < self.ticks {
            self.tick_now();
        }
    }

    /// Every robot's row is `SituationIndex::row` of its delivered readings.
    fn check_rows(&self, index: &SituationIndex) {
        for i in 0..self.x.len() {
            let s = Sensors::new(self.light[i], &self.distances[i][..self.heard_count[i] as usize]);
            assert_eq!(index.row(&s), self.rows[i] as usize, "tick {}, robot {i}: {s:?}", self.tick);
        }
    }

    /// Sense, score, look the commands up, step.
    #[inline(always)]
    fn tick_now(&mut self) {
        self.tick_timed::<false>(&mut [0.0; PHASES.len()]);
    }

    /// [`Soa::tick_now`]; with `TIMED`, the wall time of each phase is
    /// added to `spent` (for `--phases`).
    #[inline(always)]
    fn tick_timed<const TIMED: bool>(&mut self, spent: &mut [f64; PHASES.len()]) {
        let mut clock = TIMED.then(Instant::now);
        let mut lap = |phase: usize| {
            if let Some(c) = clock.as_mut() {
                let now = Instant::now();
                spent[phase] += (now - *c).as_secs_f64();
                *c = now;
            }
        };
        // Every field as a local: constants in registers, the arrays as
        // slices of one length, so that the loops vectorise.
        let Soa {
            half,
            radius,
            range2,
            range_mm,
            cap,
            height2,
            per_m,
            noisy_below,
            amplitude,
            sigma_mm,
            max_speed,
            inv_wheelbase,
            dt,
            passes,
            light_scale,
            alone,
            mean,
            p_max,
            performance,
            lights,
            x,
            y,
            c,
            s,
            light,
            heard,
            distances,
            heard_count,
            rows,
            fitness,
            v,
            w,
            genes,
            radio,
            contacts,
            light_key,
            distance_key,
            tick,
            distance_noise,
            ..
        } = self;
        let n = x.len();
        let (x, y, c, s) = (&mut x[..n], &mut y[..n], &mut c[..n], &mut s[..n]);
        let (light, heard, distances, heard_count) =
            (&mut light[..n], &mut heard[..n], &mut distances[..n], &mut heard_count[..n]);
        let (rows, fitness, v, w, genes) = (&mut rows[..n], &mut fitness[..n], &mut v[..n], &mut w[..n], &genes[..n]);
        let (height2, per_m, amplitude, below) = (*height2, *per_m, *amplitude, *noisy_below);
        // The light, noiseless, then its noise as a select.
        light.iter_mut().for_each(|l| *l = 0.0);
        for l in lights.iter().filter(|l| l.on) {
            let (lx, ly) = (l.x, l.y);
            for ((r, &x), &y) in light.iter_mut().zip(x.iter()).zip(y.iter()) {
                let (dx, dy) = (lx - x, ly - y);
                *r += exp_neg(per_m * (dx * dx + dy * dy + height2).sqrt());
            }
        }
        let base = mix(*light_key ^ tick.wrapping_mul(GOLDEN));
        for (i, r) in light.iter_mut().enumerate() {
            let h = mix(base.wrapping_add((i as u64 + 1).wrapping_mul(GOLDEN)));
            let u = (h >> 32) as f64 * (1.0 / 4_294_967_296.0);
            let noisy = (h & 0xffff_ffff) < below;
            let clamped = |v: f64| v.clamp(0.0, 1.0);
            let with_noise = clamped(*r + amplitude * (2.0 * u - 1.0));
            *r = if noisy { with_noise } else { clamped(*r) };
        }
        lap(0);
        // The radio: the nearest four in range of each robot.
        radio.update(x, y);
        heard.iter_mut().for_each(|h| *h = [f64::INFINITY; MAX_MESSAGES]);
        let range2 = *range2;
        for &(i, j) in &radio.pairs {
            let (i, j) = (i as usize, j as usize);
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            let d2 = dx * dx + dy * dy;
            let d2 = if d2 > range2 { f64::INFINITY } else { d2 };
            offer_nearest(&mut heard[i], d2);
            offer_nearest(&mut heard[j], d2);
        }
        lap(1);
        // Distances with their noise.
        let base = mix(*distance_key ^ tick.wrapping_mul(GOLDEN));
        let (cap, sigma, range_mm) = (*cap, *sigma_mm, *range_mm);
        for (i, ((h, out), count)) in heard.iter().zip(distances.iter_mut()).zip(heard_count.iter_mut()).enumerate() {
            let mut k = 0;
            while k < cap && h[k] < f64::INFINITY {
                // The counter itself as SplitMix64's state (its first output
                // is the counter mixed); slots 2^32 states apart, so that a
                // retry of the ziggurat never reaches another slot's draws.
                let mut rng = SplitMix(base.wrapping_add(((i * MAX_MESSAGES + k) as u64) << 32));
                let z: f64 = if *distance_noise { rng.sample(StandardNormal) } else { 0.0 };
                out[k] = (h[k].sqrt() * 1000.0 + sigma * z).clamp(0.0, range_mm);
                k += 1;
            }
            *count = k as u8;
        }
        lap(2);
        // The row, the fitness and the command, in one pass.
        let scale = LUT_ROWS as f64 / *p_max;
        let (alone, mean, light_scale, max_speed, inv_wheelbase) =
            (*alone, *mean, *light_scale, *max_speed, *inv_wheelbase);
        for i in 0..n {
            let count = heard_count[i] as usize;
            let d = &distances[i];
            // The sum in slot order, as SituationIndex adds them.
            let mut sum = 0.0;
            for (k, &dk) in d.iter().enumerate() {
                sum += if k < count { dk } else { 0.0 };
            }
            let dist = if count == 0 {
                alone
            } else if mean {
                sum / count as f64
            } else {
                sum
            };
            let p = dist + light_scale * (1.0 - light[i]);
            let bin = scale * p;
            let row = if bin.is_nan() { LUT_ROWS } else { bin.clamp(0.0, (LUT_ROWS - 1) as f64) as i32 as usize + 1 };
            rows[i] = row as u8;
            fitness[i] += performance[row];
            let g = &genes[i];
            let (left, right) = (g[2 * (row - 1)] * max_speed, g[2 * (row - 1) + 1] * max_speed);
            v[i] = 0.5 * (left + right);
            w[i] = (right - left) * inv_wheelbase;
        }
        lap(3);
        // The drive, then the robots pushed apart and kept inside the walls.
        let dt = *dt;
        for ((((x, y), (c, s)), &v), &w) in
            x.iter_mut().zip(y.iter_mut()).zip(c.iter_mut().zip(s.iter_mut())).zip(v.iter()).zip(w.iter())
        {
            let (ch, sh) = cos_sin_series(0.5 * w * dt);
            let mid = (*c * ch - *s * sh, *c * sh + *s * ch);
            let turned = (mid.0 * ch - mid.1 * sh, mid.0 * sh + mid.1 * ch);
            let k = 1.5 - 0.5 * (turned.0 * turned.0 + turned.1 * turned.1);
            (*c, *s) = (turned.0 * k, turned.1 * k);
            *x += v * mid.0 * dt;
            *y += v * mid.1 * dt;
        }
        lap(4);
        let min = 2.0 * *radius;
        let (min2, lim) = (min * min, *half - *radius);
        for _ in 0..*passes {
            contacts.update(x, y);
            let mut any = false;
            for &(i, j) in &contacts.pairs {
                let (i, j) = (i as usize, j as usize);
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                let d2 = dx * dx + dy * dy;
                if d2 >= min2 {
                    continue;
                }
                any = true;
                let (px, py) = separation(dx, dy, d2, min);
                x[i] -= px;
                y[i] -= py;
                x[j] += px;
                y[j] += py;
            }
            for (x, y) in x.iter_mut().zip(y.iter_mut()) {
                *x = x.clamp(-lim, lim);
                *y = y.clamp(-lim, lim);
            }
            if !any {
                break;
            }
        }
        lap(5);
        *tick += 1;
    }
}

/// The phases `--phases` times, in the order of a tick.
const PHASES: [&str; 6] =
    ["light and its noise", "radio", "distance noise", "row, fitness, command", "drive", "push apart"];

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_v3(sim: &mut Soa) {
    sim.run_now()
}

/// [`run_v3`] with each phase timed.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_timed_v3(sim: &mut Soa, spent: &mut [f64; PHASES.len()]) {
    while sim.tick < sim.ticks {
        sim.tick_timed::<true>(spent);
    }
}

/// Where the prototype's time goes at `robots` robots (the x86-64-v3 copy).
#[cfg(target_arch = "x86_64")]
fn phases(robots: usize) {
    let (cfg, setting) = world(robots);
    let index = cfg.index(&setting);
    let luts = random_luts(robots, 7);
    let mut old = cfg.simulation(&setting).unwrap();
    let mut new = Soa::new(&cfg, &index, &luts);
    let mut spent = [0.0; PHASES.len()];
    for e in 0..(4_000_000 / (robots as u64 * cfg.sim.ticks)).max(1) {
        let seed = EvaluationSeed { trial_seed: 11, index: e };
        old.reset(seed).unwrap();
        new.reset(old.poses(), seed);
        assert!(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"));
        // SAFETY: the CPU has the features the copy is compiled for.
        unsafe { run_timed_v3(&mut new, &mut spent) };
    }
    let total: f64 = spent.iter().sum();
    println!("{robots} robots, the prototype's time by phase (timed, so slower than untimed):");
    for (what, t) in PHASES.iter().zip(spent) {
        println!("  {what:24} {:5.1}%", 100.0 * t / total);
    }
}

/// The world of exp1a NDM for `robots` robots at the paper's density.
fn world(robots: usize) -> (ExperimentConfig, Setting) {
    let mut cfg = ExperimentConfig::load("exp1a").expect("the exp1a preset loads");
    cfg.sim.robots.count = robots;
    cfg.sim.arena.size_m = (robots as f64 / 50.0).sqrt();
    cfg.sim.ticks = match robots {
        0..=100 => 5000,
        101..=1000 => 2000,
        _ => 400,
    };
    (cfg.trials, cfg.generations) = (1, 1);
    cfg.validate().expect("the sized config is valid");
    (cfg, "NDM".parse().expect("NDM is a setting"))
}

fn random_luts(robots: usize, seed: u64) -> Vec<Lut> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..robots).map(|_| Lut::from_genes(&(0..GENOME_LEN).map(|_| rng.random()).collect::<Vec<_>>()).unwrap()).collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) }
}

/// Mean and standard error.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Robot-ticks per second of each core over `evaluations` evaluations.
fn timed(robots: usize, evaluations: u64, prototype_first: bool, distance_noise: bool) -> (f64, f64) {
    let (cfg, setting) = world(robots);
    let index = cfg.index(&setting);
    let luts = random_luts(robots, 7);
    let mut old = cfg.simulation(&setting).unwrap();
    let mut new = Soa::new(&cfg, &index, &luts);
    new.distance_noise = distance_noise;
    let mut controllers: Vec<LutController> = luts.iter().map(|l| LutController::new(l.clone(), index)).collect();
    let (mut old_s, mut new_s) = (0.0, 0.0);
    for order in 0..2 {
        let prototype = (order == 0) == prototype_first;
        for e in 0..evaluations {
            let seed = EvaluationSeed { trial_seed: 11, index: e };
            old.reset(seed).unwrap();
            let t = Instant::now();
            if prototype {
                new.reset(old.poses(), seed);
                new.run(None);
                new_s += t.elapsed().as_secs_f64();
            } else {
                std::hint::black_box(old.run(&mut controllers));
                old_s += t.elapsed().as_secs_f64();
            }
        }
    }
    let robot_ticks = (evaluations * cfg.sim.ticks * robots as u64) as f64;
    (robot_ticks / old_s, robot_ticks / new_s)
}

/// End metrics and fitness of both cores over the same placements.
fn compare_models(robots: usize, placements: u64) {
    let (cfg, setting) = world(robots);
    let index = cfg.index(&setting);
    // An evolved-looking LUT for all (fast toward the light when the row is
    // bad, slow when good) and random LUTs, one per robot.
    let mut phototactic = Vec::new();
    for row in 0..LUT_ROWS {
        let turn = row as f64 / (LUT_ROWS - 1) as f64;
        phototactic.extend([0.3 + 0.7 * turn, 0.3 * (1.0 - turn)]);
    }
    let hand = Lut::from_genes(&phototactic).unwrap();
    for (name, luts) in [("one LUT for all", vec![hand; robots]), ("random LUTs", random_luts(robots, 3))] {
        let mut old = cfg.simulation(&setting).unwrap();
        let mut new = Soa::new(&cfg, &index, &luts);
        let mut controllers: Vec<LutController> = luts.iter().map(|l| LutController::new(l.clone(), index)).collect();
        let mut cols: [Vec<f64>; 6] = Default::default();
        for e in 0..placements {
            let seed = EvaluationSeed { trial_seed: 5, index: e };
            old.reset(seed).unwrap();
            new.reset(old.poses(), seed);
            new.run(if e == 0 { Some(&index) } else { None });
            let a = old.run(&mut controllers);
            let m =
                EvaluationMetrics::compute(&new.poses(), &new.lights, index.task, &cfg.metrics, cfg.sim.arena.size_m);
            let per_robot_tick = |f: &[f64]| f.iter().sum::<f64>() / (robots as u64 * cfg.sim.ticks) as f64;
            cols[0].push(per_robot_tick(&a.fitness));
            cols[1].push(per_robot_tick(&new.fitness));
            cols[2].push(a.metrics.phototaxis_fraction);
            cols[3].push(m.phototaxis_fraction);
            cols[4].push(a.metrics.largest_cluster_fraction);
            cols[5].push(m.largest_cluster_fraction);
        }
        println!("{robots} robots, {name}, {placements} placements: mean ± SE (today's core | prototype)");
        for (k, what) in ["fitness per robot-tick", "share near the light", "largest cluster share"].iter().enumerate()
        {
            let ((a, sa), (b, sb)) = (mean_se(&cols[2 * k]), mean_se(&cols[2 * k + 1]));
            println!("  {what:24} {a:.4} ± {sa:.4} | {b:.4} ± {sb:.4}");
        }
    }
}

fn main() {
    let mut sizes = Vec::new();
    let mut runs = 5;
    let mut by_phase = false;
    let mut distance_noise = true;
    let mut args = std::env::args().skip(1);
    let usage = |what: &str| -> ! {
        eprintln!(
            "core_prototype: {what}; usage: core_prototype [ROBOTS...] [--runs N] [--phases] [--without-distance-noise]"
        );
        std::process::exit(2)
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--phases" => by_phase = true,
            "--without-distance-noise" => distance_noise = false,
            "--runs" => match args.next().and_then(|r| r.parse().ok()) {
                Some(r) if r > 0 => runs = r,
                _ => usage("--runs needs a positive count"),
            },
            s => match s.parse::<usize>() {
                Ok(n) if (1..=kilobot_sim::MAX_ROBOTS).contains(&n) => sizes.push(n),
                _ => usage(&format!("'{s}' is not a robot count (1 to {})", kilobot_sim::MAX_ROBOTS)),
            },
        }
    }
    if sizes.is_empty() {
        sizes = vec![50, 500, 5000];
    }
    #[cfg(target_arch = "x86_64")]
    if by_phase {
        sizes.iter().for_each(|&n| phases(n));
        return;
    }
    // The polynomial exp against libm's over the light's range.
    let worst = (0..100_000)
        .map(|k| -30.0 * k as f64 / 100_000.0)
        .map(|x: f64| ((exp_neg(x) - x.exp()) / x.exp()).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-15, "exp_neg is off by {worst:e}");
    println!("exp_neg: worst relative error {worst:.2e} on [-30, 0]");
    compare_models(50, 40);
    for &robots in &sizes {
        let evaluations = (4_000_000 / (robots as u64 * world(robots).0.sim.ticks)).max(1);
        let (mut olds, mut news, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
        for run in 0..runs {
            let (old, new) = timed(robots, evaluations, run % 2 == 0, distance_noise);
            println!(
                "{robots} robots, run {run}: today's core {:.2}, prototype {:.2} M robot-ticks/s",
                old / 1e6,
                new / 1e6
            );
            olds.push(old);
            news.push(new);
            ratios.push(new / old);
        }
        let (o, n, r) = (median(&mut olds), median(&mut news), median(&mut ratios));
        println!(
            "{robots} robots: medians {:.2} | {:.2} M robot-ticks/s, ratio {r:.2} (median of paired ratios)",
            o / 1e6,
            n / 1e6
        );
    }
}
