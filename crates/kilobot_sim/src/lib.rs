//! The Kilobot swarm simulation core (MODEL.md §2 to §4, §6 and §8).
//!
//! [`Simulation`] owns the arena, the robot bodies (differential-drive
//! discs, moved by the kinematic backend or by rapier2d), the lights of a
//! [`Scenario`], the sensor and radio models with their noise, and the
//! fitness bookkeeping. It takes a seed and motor commands and returns
//! sensor readings, poses, fitness and metrics.
//!
//! Architecture invariant: this crate never does I/O. No files, no clocks, no
//! threads, no DDS, no MCAP: the ROS 2 node and the in-process evaluator both
//! drive it through the same `sense` / `step` calls, so they compute the same
//! numbers.

mod config;
mod frame;
mod grid;
mod isa;
pub mod kernels;
mod light;
mod metrics;
mod neighbours;
mod physics;
mod rng;
mod scenario;
mod sim;

pub use config::{
    ArenaConfig, CommConfig, ConfigError, FitnessConfig, LightConfig, MAX_ARENA_M, MAX_ROBOTS, MAX_TICKS, Motion,
    NoiseConfig, PhysicsBackend, PhysicsConfig, RobotConfig, SimConfig, UnknownBackend, UnknownMotion,
};
pub use frame::Frame;
pub use light::{Light, light_reading};
pub use metrics::{EvaluationMetrics, MetricsConfig, cluster_labels, cluster_sizes};
pub use physics::{KinematicPhysics, Physics, Pose, RapierPhysics};
pub use rng::{EvaluationSeed, Stream, stream_seed};
pub use scenario::Scenario;
pub use sim::{EvaluationOutcome, PlacementError, Simulation, local_performance};
