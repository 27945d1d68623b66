//! QoS set explicitly everywhere: ros2-client's defaults (KeepLast 1, best
//! effort subscriptions) differ from ROS 2's and lose lockstep messages.
//! Depths and durability come from the topic table (`Delivery`), the same
//! values a bag records as each topic's offered QoS.

use kilobot_msgs::topics::Delivery;
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};

/// Reliable, volatile, KeepLast(depth): lockstep topics and services. A
/// write into a full reliable window (a reader that stopped acknowledging:
/// a peer that died and is not yet forgotten) fails at once instead of
/// blocking the node: the lockstep notices the robot fall silent.
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable, transient local, KeepLast(1): latched descriptions (the arena).
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: Delivery::Latched.depth() })
}

/// The QoS both ends of a topic of `delivery` use.
pub fn of(delivery: Delivery) -> QosProfile {
    match delivery.transient_local() {
        true => latched(),
        false => reliable(delivery.depth()),
    }
}

/// What a recorder subscribes with, and a replay publishes with: the
/// topic's own durability, and deep enough that nothing is lost while a
/// recorder drains (ROS2_NOTES: a reliable reader silently drops beyond its cache).
/// A replay as fast as possible may outrun the readers' acknowledgements,
/// so its writes wait for room (up to a second) rather than fail.
pub fn recording(delivery: Delivery) -> QosProfile {
    let q = match delivery.transient_local() {
        true => latched(),
        false => reliable(Delivery::Stream.depth() * 10),
    };
    q.reliability_reliable(WhenFull::Wait(std::time::Duration::from_secs(1)))
}

/// The parameter services of a node, as rclcpp offers them
/// (`rmw_qos_profile_parameters`: reliable, volatile, KeepLast 1000).
pub fn parameter_services() -> QosProfile {
    reliable(1000)
}
