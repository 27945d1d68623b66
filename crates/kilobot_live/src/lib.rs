//! Watch a run live in Foxglove (or Lichtblick) with no ROS install: a
//! Foxglove WebSocket server in our own process, built on the Foxglove SDK
//! ([`server`]), whose channels are the bag's topics with the bag's
//! `ros2msg` schemas and CDR bytes, the messages built by
//! [`kilobot_ros::traffic`] as the simulator node and the bag build them.
//! [`watch`] streams a live evolution, [`stream`] one evaluation or a
//! simulator node's ticks, [`play`] plays a bag.

pub mod play;
pub mod server;
pub mod stream;
pub mod watch;

pub use server::{LiveError, LiveServer};
pub use watch::{FoxgloveArgs, ServeArgs, Show, Watch};
