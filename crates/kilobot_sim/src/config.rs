//! The typed, validated configuration of one simulated evaluation.
//!
//! Every constant of MODEL.md §2 to §4 and §6 is a field here; the presets
//! under `presets/` give each its default (MODEL.md) with a comment. Values are SI
//! (metres, seconds, radians) except where a field name says otherwise
//! (`_mm`, `_deg`), following the paper's own units for distances.

use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// A configuration value that cannot work, with the field's path and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ConfigError {
    /// Dotted path of the offending field, e.g. `sim.robots.count`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ConfigError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError { field: field.into(), message: message.into() }
    }

    /// The same error with `prefix.` put before its field path.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }
}

/// The largest arena side: the grids over it are capped, but sensing,
/// placement and plots assume a lab-sized world.
pub const MAX_ARENA_M: f64 = 1000.0;
/// The largest swarm a run may ask for (the neighbour lists and the bag's
/// per-robot topics are sized for it).
pub const MAX_ROBOTS: usize = 10_000;
/// The longest evaluation, in ticks (10^8 ticks of 0.1 s: 116 days).
pub const MAX_TICKS: u64 = 100_000_000;

pub(crate) fn check(ok: bool, field: &str, message: impl FnOnce() -> String) -> Result<(), ConfigError> {
    if ok { Ok(()) } else { Err(ConfigError::new(field, message())) }
}

fn positive(value: f64, field: &str) -> Result<(), ConfigError> {
    check(value.is_finite() && value > 0.0, field, || format!("must be a positive number, got {value}"))
}

fn non_negative(value: f64, field: &str) -> Result<(), ConfigError> {
    check(value.is_finite() && value >= 0.0, field, || format!("must be a number >= 0, got {value}"))
}

fn probability(value: f64, field: &str) -> Result<(), ConfigError> {
    check((0.0..=1.0).contains(&value), field, || format!("must be a probability in [0, 1], got {value}"))
}

/// The square arena, centred on the origin and enclosed by walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaConfig {
    /// Side length of the square arena in metres (1.0).
    pub size_m: f64,
}

/// The robots' bodies and drive (MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Number of robots; one GA individual each in heterogeneous evaluation (50).
    pub count: usize,
    /// Body radius in metres (0.0165).
    pub radius_m: f64,
    /// Body mass in kg (0.01).
    pub mass_kg: f64,
    /// Distance between the two legs in metres (0.025).
    pub wheelbase_m: f64,
    /// Wheel speed at motor value 1, in m/s (0.01).
    pub max_speed_m_s: f64,
    /// How a motor command moves the body: `differential` (MODEL.md §2, the
    /// default) or `kilobot` (§10: each motor on or off).
    #[serde(default, skip_serializing_if = "Motion::is_differential")]
    pub motion: Motion,
    /// Kilobot motion: the forward speed when both motors run, in m/s (0.01).
    #[serde(default = "default_kilobot_forward", skip_serializing_if = "is_default_kilobot_forward")]
    pub kilobot_forward_m_s: f64,
    /// Kilobot motion: the turn rate when one motor runs, in degrees a second (45).
    #[serde(default = "default_kilobot_turn", skip_serializing_if = "is_default_kilobot_turn")]
    pub kilobot_turn_deg_s: f64,
}

/// How a motor command moves a robot's body (MODEL.md §2 and §10).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Wheels at any speed in [0, 1] of the maximum: the paper's drive.
    #[default]
    Differential,
    /// Two motors, each on (a LUT value of at least 0.5) or off: forward,
    /// a turn about one leg, or standing still, as a real Kilobot moves.
    Kilobot,
}

impl Motion {
    /// Every motion model, the default first.
    pub const ALL: [Motion; 2] = [Motion::Differential, Motion::Kilobot];

    /// The name a config file and the command line use (serde's name of the variant).
    pub fn name(self) -> &'static str {
        match self {
            Motion::Differential => "differential",
            Motion::Kilobot => "kilobot",
        }
    }

    fn is_differential(&self) -> bool {
        *self == Motion::Differential
    }
}

impl std::fmt::Display for Motion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A motion model name that is none of [`Motion::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown motion model '{0}': {names}", names = Motion::ALL.map(Motion::name).join(" or "))]
pub struct UnknownMotion(pub String);

impl std::str::FromStr for Motion {
    type Err = UnknownMotion;

    fn from_str(s: &str) -> Result<Motion, UnknownMotion> {
        Motion::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| UnknownMotion(s.to_string()))
    }
}

/// A Kilobot's forward speed, about 1 cm/s.
const KILOBOT_FORWARD_M_S: f64 = 0.01;
/// A Kilobot's turn rate, about 45 degrees a second.
const KILOBOT_TURN_DEG_S: f64 = 45.0;

fn default_kilobot_forward() -> f64 {
    KILOBOT_FORWARD_M_S
}

fn default_kilobot_turn() -> f64 {
    KILOBOT_TURN_DEG_S
}

fn is_default_kilobot_forward(v: &f64) -> bool {
    *v == KILOBOT_FORWARD_M_S
}

fn is_default_kilobot_turn(v: &f64) -> bool {
    *v == KILOBOT_TURN_DEG_S
}

/// The light sensor model (MODEL.md §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightConfig {
    /// Height of every light above the floor in metres (0.1).
    pub height_m: f64,
    /// Intensity I of every light (1.0); larger reaches farther.
    pub intensity: f64,
    /// Multiply each light's contribution by ARGoS's (1 - dtheta/pi) (false).
    pub orientation_factor: bool,
    /// Angle of the light sensor from the heading, in degrees, used only with
    /// `orientation_factor` (100).
    pub sensor_angle_deg: f64,
}

/// Sensor noise (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseConfig {
    /// Probability that a light reading gets uniform noise (0.2).
    pub light_probability: f64,
    /// Half-width of that uniform noise on the normalised reading (1.0).
    pub light_amplitude: f64,
    /// Standard deviation of the Gaussian noise on each distance, in mm (1.0).
    pub distance_sigma_mm: f64,
}

/// The infrared radio (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommConfig {
    /// Communication range in mm, centre to centre (100).
    pub range_mm: f64,
    /// Most messages a robot hears per tick, the nearest first (4, at most 4).
    pub max_messages: usize,
    /// ARGoS's conflict model: a sender with k other transmitters in range gets
    /// through with probability 1/(k+1) (false; MODEL.md §4 says why).
    pub conflicts: bool,
    /// Independent probability of losing each received message (0).
    pub drop_probability: f64,
}

/// Which physics engine moves the bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhysicsBackend {
    /// rapier2d rigid bodies with contacts.
    Rapier2d,
    /// Exact differential drive plus push-apart passes (Kilombo-style), pairs from a neighbour list.
    Kinematic,
}

impl PhysicsBackend {
    /// Every backend, the default first.
    pub const ALL: [PhysicsBackend; 2] = [PhysicsBackend::Kinematic, PhysicsBackend::Rapier2d];

    /// The name a config file and the command line use (serde's name of the variant).
    pub fn name(self) -> &'static str {
        match self {
            PhysicsBackend::Rapier2d => "rapier2d",
            PhysicsBackend::Kinematic => "kinematic",
        }
    }
}

impl std::fmt::Display for PhysicsBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A backend name that is none of [`PhysicsBackend::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown physics backend '{0}': {names}", names = PhysicsBackend::ALL.map(PhysicsBackend::name).join(" or "))]
pub struct UnknownBackend(pub String);

impl std::str::FromStr for PhysicsBackend {
    type Err = UnknownBackend;

    fn from_str(s: &str) -> Result<PhysicsBackend, UnknownBackend> {
        PhysicsBackend::ALL.into_iter().find(|b| b.name() == s).ok_or_else(|| UnknownBackend(s.to_string()))
    }
}

/// Physics engine settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    pub backend: PhysicsBackend,
    /// Physics steps per control tick (1).
    pub substeps: usize,
    /// rapier2d: solver iterations per step (2; rapier's default is 4).
    /// kinematic: push-apart passes per step.
    pub solver_iterations: usize,
}

/// The local performance P(k) = max_k * k^-alpha summed into each robot's fitness (MODEL.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitnessConfig {
    /// Performance of the best row (20).
    pub max_k: f64,
    /// Power-law exponent (3).
    pub alpha: f64,
    /// The share of an evaluation's ticks, counted back from its last, whose
    /// rows are scored: 1 (MODEL.md §6, every tick) down to just above 0. Beyond
    /// the paper: below 1 the fitness rewards where the robots are late in
    /// the evaluation (after exp2a's light went off, near exp2b's light's
    /// end), not on the way there. See [`FitnessConfig::first_scored_tick`].
    #[serde(default = "every_tick")]
    pub scored_share: f64,
}

fn every_tick() -> f64 {
    1.0
}

/// Everything one evaluation needs besides the controllers and the seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    pub arena: ArenaConfig,
    pub robots: RobotConfig,
    /// Length of one control tick in seconds (0.1).
    pub tick_s: f64,
    /// Control ticks per evaluation (5000 = 500 s).
    pub ticks: u64,
    pub light: LightConfig,
    pub scenario: Scenario,
    pub noise: NoiseConfig,
    pub comm: CommConfig,
    pub physics: PhysicsConfig,
}

/// Random sequential placement jams near 55% area coverage; we refuse
/// configurations above this share of the usable area so that placement
/// finishes quickly.
pub const MAX_PLACEMENT_COVERAGE: f64 = 0.45;

impl SimConfig {
    /// The most robots of this radius the arena accepts.
    pub fn max_robots(&self) -> usize {
        let usable = (self.arena.size_m - 2.0 * self.robots.radius_m).max(0.0);
        let disc = std::f64::consts::PI * self.robots.radius_m * self.robots.radius_m;
        (MAX_PLACEMENT_COVERAGE * usable * usable / disc).floor() as usize
    }

    /// Checks every field; the error names the first bad one and what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(self.arena.size_m, "arena.size_m")?;
        check(self.arena.size_m <= MAX_ARENA_M, "arena.size_m", || {
            format!("must be at most {MAX_ARENA_M} m, got {}", self.arena.size_m)
        })?;
        let r = &self.robots;
        positive(r.radius_m, "robots.radius_m")?;
        check(2.0 * r.radius_m < self.arena.size_m, "robots.radius_m", || {
            format!("a robot of radius {} m does not fit in a {} m arena", r.radius_m, self.arena.size_m)
        })?;
        positive(r.mass_kg, "robots.mass_kg")?;
        positive(r.wheelbase_m, "robots.wheelbase_m")?;
        positive(r.max_speed_m_s, "robots.max_speed_m_s")?;
        positive(r.kilobot_forward_m_s, "robots.kilobot_forward_m_s")?;
        positive(r.kilobot_turn_deg_s, "robots.kilobot_turn_deg_s")?;
        let max = self.max_robots();
        check(r.count <= MAX_ROBOTS, "robots.count", || format!("must be at most {MAX_ROBOTS}, got {}", r.count))?;
        check((1..=max).contains(&r.count), "robots.count", || {
            format!(
                "must be between 1 and {max} (robots of radius {} m fill at most {:.0}% of a {} m arena), got {}",
                r.radius_m,
                100.0 * MAX_PLACEMENT_COVERAGE,
                self.arena.size_m,
                r.count
            )
        })?;
        positive(self.tick_s, "tick_s")?;
        check((1..=MAX_TICKS).contains(&self.ticks), "ticks", || {
            format!("must be between 1 and {MAX_TICKS}, got {}", self.ticks)
        })?;
        non_negative(self.light.height_m, "light.height_m")?;
        positive(self.light.intensity, "light.intensity")?;
        check(self.light.sensor_angle_deg.is_finite(), "light.sensor_angle_deg", || "must be a number".into())?;
        self.scenario.validate(self.arena.size_m, self.ticks).map_err(|e| e.within("scenario"))?;
        probability(self.noise.light_probability, "noise.light_probability")?;
        non_negative(self.noise.light_amplitude, "noise.light_amplitude")?;
        non_negative(self.noise.distance_sigma_mm, "noise.distance_sigma_mm")?;
        positive(self.comm.range_mm, "comm.range_mm")?;
        let cap = kilobot_controller::MAX_MESSAGES;
        check((1..=cap).contains(&self.comm.max_messages), "comm.max_messages", || {
            format!("must be between 1 and {cap} (a Kilobot's receive buffer), got {}", self.comm.max_messages)
        })?;
        probability(self.comm.drop_probability, "comm.drop_probability")?;
        check((1..=100).contains(&self.physics.substeps), "physics.substeps", || {
            format!("must be between 1 and 100, got {}", self.physics.substeps)
        })?;
        check((1..=100).contains(&self.physics.solver_iterations), "physics.solver_iterations", || {
            format!("must be between 1 and 100, got {}", self.physics.solver_iterations)
        })?;
        Ok(())
    }
}

impl SimConfig {
    /// The paper's world (presets/exp1a.yaml's sim section) for unit tests
    /// inside this crate; the presets themselves live in `presets/` (read by kilobot_evolve).
    #[cfg(test)]
    pub(crate) fn paper_for_tests(robots: usize) -> SimConfig {
        SimConfig {
            arena: ArenaConfig { size_m: 1.0 },
            robots: RobotConfig {
                count: robots,
                radius_m: 0.0165,
                mass_kg: 0.01,
                wheelbase_m: 0.025,
                max_speed_m_s: 0.01,
                motion: Motion::Differential,
                kilobot_forward_m_s: KILOBOT_FORWARD_M_S,
                kilobot_turn_deg_s: KILOBOT_TURN_DEG_S,
            },
            tick_s: 0.1,
            ticks: 5000,
            light: LightConfig { height_m: 0.1, intensity: 1.0, orientation_factor: false, sensor_angle_deg: 100.0 },
            scenario: crate::Scenario::Centre { light: [0.0, 0.0] },
            noise: NoiseConfig { light_probability: 0.2, light_amplitude: 1.0, distance_sigma_mm: 1.0 },
            comm: CommConfig { range_mm: 100.0, max_messages: 4, conflicts: false, drop_probability: 0.0 },
            physics: PhysicsConfig { backend: PhysicsBackend::Kinematic, substeps: 1, solver_iterations: 2 },
        }
    }
}

impl FitnessConfig {
    /// The paper's fitness (MODEL.md §6): P(k) = 20 k^-3, every tick scored.
    pub const PAPER: FitnessConfig = FitnessConfig { max_k: 20.0, alpha: 3.0, scored_share: 1.0 };

    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(self.max_k, "max_k")?;
        non_negative(self.alpha, "alpha")?;
        check(self.scored_share > 0.0 && self.scored_share <= 1.0, "scored_share", || {
            format!("must be above 0 and at most 1 (1: every tick), got {}", self.scored_share)
        })
    }

    /// The first tick of an evaluation of `ticks` ticks whose row is scored:
    /// the last `ceil(scored_share * ticks)` ticks are (at least one), so 0
    /// for the paper's `scored_share: 1`.
    pub fn first_scored_tick(&self, ticks: u64) -> u64 {
        let scored = ((self.scored_share * ticks as f64).ceil() as u64).clamp(1, ticks.max(1));
        ticks.saturating_sub(scored)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backend_names_are_serde_names() {
        use serde::Deserialize;
        for b in PhysicsBackend::ALL {
            let de = serde::de::value::StrDeserializer::<serde::de::value::Error>::new(b.name());
            assert_eq!(PhysicsBackend::deserialize(de).unwrap(), b);
            assert_eq!(b.name().parse::<PhysicsBackend>().unwrap(), b);
        }
        assert!("rapier".parse::<PhysicsBackend>().unwrap_err().to_string().contains("kinematic or rapier2d"));
    }

    #[test]
    fn motion_names_are_serde_names() {
        use serde::Deserialize;
        for m in Motion::ALL {
            let de = serde::de::value::StrDeserializer::<serde::de::value::Error>::new(m.name());
            assert_eq!(Motion::deserialize(de).unwrap(), m);
            assert_eq!(m.name().parse::<Motion>().unwrap(), m);
        }
        assert!("wheels".parse::<Motion>().unwrap_err().to_string().contains("differential or kilobot"));
    }
}
