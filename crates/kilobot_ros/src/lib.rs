//! The kilobots ROS 2 graph over ros2-client and rustdds: no ROS install
//! needed, and it talks to ROS 2 tools on the same machine. Every piece of
//! the project that speaks DDS is here.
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
//!   `evaluate`; [`graph`] runs whole trials over it.
//! - [`dispatch::Dispatcher`]: evaluations spread over any number of
//!   simulator workers (each in its own namespace, on this host or
//!   others), found through their announcements on `/kilobots/workers`.
//! - [`traffic`]: the messages of one tick, built once for the simulator
//!   node and for the bag writer ([`record`]) alike.
//! - [`recorder`] (what crosses DDS or Zenoh, into a bag) and [`replay`] (a bag
//!   published again).
//!
//! Topic names, types and delivery come from `kilobot_msgs::topics`;
//! [`qos`] maps a delivery to its DDS QoS. The simulation, the controllers
//! and the GA are the same library code as the embedded run; this crate
//! only moves their inputs and outputs over DDS.

pub mod affinity;
pub mod args;
pub mod client;
pub mod controller_node;
pub mod dispatch;
pub mod endpoint;
pub mod graph;
pub mod introspect;
pub mod net;
pub mod qos;
pub mod record;
pub mod recorder;
pub mod replay;
pub mod rmw;
pub mod security;
pub mod sim_node;
pub mod traffic;
mod wire_types;

/// What went wrong talking ROS 2.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// ros2-client or rustdds refused while we were doing `what`.
    #[error("{what}: {source}")]
    Dds { what: String, source: Box<dyn std::error::Error + Send + Sync> },
    /// A peer did not do its part of the protocol (no answer, a refusal).
    #[error("{0}")]
    Protocol(String),
    /// The environment asks for something impossible.
    #[error("{0}")]
    Environment(String),
    /// A security file (keystore, enclave) cannot be used.
    #[error(transparent)]
    Security(#[from] security::SecurityError),
    /// A bag could not be read or written.
    #[error(transparent)]
    Bag(#[from] kilobot_bag::BagError),
    /// Controllers did not answer `set_lut` in time: dead, or restarting.
    #[error(
        "the controller for robots {} did not answer set_lut within {timeout:?}; is kilobot_controller_node running?",
        crate::args::robot_ranges(robots)
    )]
    Unanswered { robots: Vec<usize>, timeout: std::time::Duration },
    /// The run was asked to stop (a signal) while this waited on a peer.
    #[error("stopped while waiting on the graph")]
    Stopped,
}

pub type Result<T> = std::result::Result<T, RosError>;

/// Wraps an error of ros2-client or rustdds with what was being done.
pub(crate) fn ctx<E: std::error::Error + Send + Sync + 'static>(what: &str) -> impl FnOnce(E) -> RosError + '_ {
    move |e| RosError::Dds { what: what.to_string(), source: Box::new(e) }
}
