//! The one list of the wire types a bag of ours holds, for code that gets
//! a type only as its name (`pkg/msg/Type`) at run time: the recorder's
//! subscriptions and the replay's publishers. Each type also says where
//! its own sim time is ([`Stamped`]), so that a recorder logs it at that time.

use kilobot_msgs as wire;

/// A message's own simulated time, where it carries one (a tick or a stamp).
pub trait Stamped: wire::WireType + ros2_client::Message {
    fn sim_ns(&self, tick_s: f64) -> Option<u64>;
}

macro_rules! by_tick {
    ($($t:ty),*) => {$(
        impl Stamped for $t {
            fn sim_ns(&self, tick_s: f64) -> Option<u64> {
                Some(wire::tick_ns(self.tick, tick_s))
            }
        }
    )*};
}
by_tick!(wire::LightReading, wire::Neighbours, wire::MotorCommand, wire::Lights, wire::Diagnostics);

impl Stamped for wire::Clock {
    fn sim_ns(&self, _: f64) -> Option<u64> {
        Some(self.clock.nanos())
    }
}

impl Stamped for wire::PoseArray {
    fn sim_ns(&self, _: f64) -> Option<u64> {
        Some(self.header.stamp.nanos())
    }
}

impl Stamped for wire::MarkerArray {
    fn sim_ns(&self, _: f64) -> Option<u64> {
        self.markers.first().map(|m| m.header.stamp.nanos())
    }
}

impl Stamped for wire::GenerationStats {
    fn sim_ns(&self, _: f64) -> Option<u64> {
        None
    }
}

impl Stamped for wire::Population {
    fn sim_ns(&self, _: f64) -> Option<u64> {
        None
    }
}

/// Runs `$body` with `$T` the wire type named `$ros_type`, or `$other` when
/// no type of ours has that name.
macro_rules! with_wire_type {
    ($ros_type:expr, $T:ident => $body:expr, else $other:expr) => {{
        use kilobot_msgs as w;
        let ros_type: &str = $ros_type;
        if ros_type == w::Clock::ROS_TYPE {
            type $T = w::Clock;
            $body
        } else if ros_type == w::PoseArray::ROS_TYPE {
            type $T = w::PoseArray;
            $body
        } else if ros_type == w::MarkerArray::ROS_TYPE {
            type $T = w::MarkerArray;
            $body
        } else if ros_type == w::LightReading::ROS_TYPE {
            type $T = w::LightReading;
            $body
        } else if ros_type == w::Neighbours::ROS_TYPE {
            type $T = w::Neighbours;
            $body
        } else if ros_type == w::MotorCommand::ROS_TYPE {
            type $T = w::MotorCommand;
            $body
        } else if ros_type == w::GenerationStats::ROS_TYPE {
            type $T = w::GenerationStats;
            $body
        } else if ros_type == w::Diagnostics::ROS_TYPE {
            type $T = w::Diagnostics;
            $body
        } else if ros_type == w::Lights::ROS_TYPE {
            type $T = w::Lights;
            $body
        } else if ros_type == w::Population::ROS_TYPE {
            type $T = w::Population;
            $body
        } else {
            $other
        }
    }};
}
pub(crate) use with_wire_type;
