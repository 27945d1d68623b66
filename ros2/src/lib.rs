//! The kilobots ROS 2 graph over ros2-client and rustdds: no ROS install
//! needed, and it talks to ROS 2 tools on the same machine.
//!
//! - [`sim_node::SimNode`]: the simulator. Per robot i it publishes
//!   `/kilobot_i/light` and `/kilobot_i/neighbours` and subscribes to
//!   `/kilobot_i/motor_cmd`; it publishes `/clock` (rosgraph_msgs/Clock),
//!   `/kilobots/poses`, `/kilobots/markers`, `/kilobots/lights`,
//!   `/kilobots/diagnostics`, the arena (transient local), and serves
//!   `/kilobots/reset` and `/kilobots/evaluate`. Evaluations run in
//!   lockstep: tick k advances only when every robot's command for tick k has
//!   arrived, or its per-tick timeout has passed.
//! - [`controller_node::ControllerHost`]: LUT controllers for any set of
//!   robots, one ROS node each, sharing one Context, each with a `set_lut`
//!   service.
//! - [`client::GraphClient`]: what the GA calls: `set_lut` per robot, then
//!   `evaluate`.
//!
//! The simulation, the controllers and the GA are the same library code as
//! the embedded run; this crate only moves their inputs and outputs over DDS.

pub mod args;
pub mod client;
pub mod controller_node;
pub mod net;
pub mod qos;
pub mod sim_node;
pub mod state;

/// Anything that went wrong talking ROS 2, as a sentence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct RosError(pub String);

pub type Result<T> = std::result::Result<T, RosError>;

/// Maps any debuggable error into a [`RosError`] that says what was being done.
pub(crate) fn ctx<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> RosError + '_ {
    move |e| RosError(format!("{what}: {e:?}"))
}
