//! QoS set explicitly everywhere: ros2-client's defaults (KeepLast 1, best
//! effort subscriptions) differ from ROS 2's and lose lockstep messages.

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};

/// Reliable, volatile, KeepLast(depth): lockstep topics and services.
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable, transient local, KeepLast(1): latched descriptions (the arena).
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Lockstep depth: one message per topic per tick, so a small depth loses nothing.
pub const LOCKSTEP_DEPTH: usize = 16;
/// Streaming topics a viewer or recorder reads (poses, markers, clock).
pub const STREAM_DEPTH: usize = 100;
