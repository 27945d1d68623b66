//! Creating DDS endpoints from the topic table (`kilobot_msgs::topics`):
//! names, message and service type names taken from the wire types'
//! `ROS_TYPE`, never written out again here.

use crate::introspect::NodeTools;
use crate::{Result, ctx};
use kilobot_msgs::Service;
use kilobot_msgs::topics::{Namespace, Topic};
use ros2_client::dds::{Client, Node, Server, ServiceMapping, Subscription};
use ros2_client::{MessageInfo, NodeName, NodeOptions, QosProfile};
use std::collections::BTreeMap;

/// A DDS node without rosout and parameter services (our nodes make theirs
/// with [`crate::rmw::Context::node`], on either middleware).
pub fn node(context: &ros2_client::dds::Context, namespace: &str, name: &str) -> Result<Node> {
    context
        .new_node(
            NodeName::new(namespace, name).map_err(ctx("node name"))?,
            NodeOptions::new().enable_rosout(false).start_parameter_services(false),
        )
        .map_err(ctx("creating a node"))
}

pub use crate::rmw::{message_type_name, ros_name};

/// The DDS topic of `topic` with `qos`.
pub fn topic(node: &mut Node, topic: Topic, qos: &QosProfile) -> Result<rustdds::Topic> {
    named_topic(node, &topic.name(), topic.ros_type(), qos)
}

/// The DDS topic of `topic` inside worker namespace `ns` (see [`Topic::name_in`]).
pub fn topic_in(node: &mut Node, ns: &Namespace, topic: Topic, qos: &QosProfile) -> Result<rustdds::Topic> {
    named_topic(node, &topic.name_in(ns), topic.ros_type(), qos)
}

/// The namespace of a node in worker namespace `ns` whose own namespace is `inner` (e.g. `/kilobot_3`).
pub fn node_namespace(ns: &Namespace, inner: &str) -> String {
    let full = ns.resolve(if inner == "/" { "" } else { inner });
    if full.is_empty() { "/".to_string() } else { full }
}

/// The DDS topic named `full` of ROS type `ros_type` with `qos`.
fn named_topic(node: &mut Node, full: &str, ros_type: &str, qos: &QosProfile) -> Result<rustdds::Topic> {
    node.create_topic(&ros_name(full)?, message_type_name(ros_type)?, qos)
        .map_err(ctx(&format!("creating topic {full}")))
}

/// How our services lay out requests and replies: whichever way each peer
/// does. A server answers each request in the layout it came in (Fast
/// DDS's, where the request's identity travels in inline QoS, or
/// rmw_cyclonedds's 16-byte header at the start of the payload); a client
/// writes in rmw_cyclonedds's layout to a server on Cyclone DDS and in Fast
/// DDS's to any other (vendored ros2-client, `ServiceMapping::Auto`).
pub const SERVICE_LAYOUT: ServiceMapping = ServiceMapping::Auto;

/// A server of service `S` at `namespace/name`.
pub fn server<S: Service>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: &QosProfile,
) -> Result<Server<S::Request, S::Response>>
where
    S::Request: ros2_client::Message,
    S::Response: ros2_client::Message,
{
    let (full, ty, what) = crate::rmw::service_names::<S>(namespace, name)?;
    node.create_server(SERVICE_LAYOUT, &full, &ty, qos.clone(), qos.clone()).map_err(ctx(&format!("{what} service")))
}

/// A client of service `S` at `namespace/name`.
pub fn client<S: Service>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: &QosProfile,
) -> Result<Client<S::Request, S::Response>>
where
    S::Request: ros2_client::Message,
    S::Response: ros2_client::Message,
{
    let (full, ty, what) = crate::rmw::service_names::<S>(namespace, name)?;
    node.create_client(SERVICE_LAYOUT, &full, &ty, qos.clone(), qos.clone()).map_err(ctx(&format!("{what} client")))
}

/// Waits up to `timeout` for events on `poll`. A signal that interrupts the
/// wait (EINTR: Ctrl-C, a child process ending) is a short wait, not an
/// error: the caller's loop looks at its stop flag and waits again.
pub fn poll_retrying(
    poll: &mut rustdds::mio1::Poll,
    events: &mut rustdds::mio1::Events,
    timeout: std::time::Duration,
) -> std::io::Result<()> {
    match poll.poll(events, Some(timeout)) {
        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
            events.clear();
            Ok(())
        }
        other => other,
    }
}

/// A subscription of either kind: DDS's own, or one on the middleware a
/// node speaks ([`crate::rmw::Subscription`]).
pub trait Takes<T> {
    /// The next sample, if one has come; an error is one that did not decode.
    fn take_sample(&self) -> ros2_client::ReadResult<Option<(T, MessageInfo)>>;
}

impl<T: serde::de::DeserializeOwned + 'static> Takes<T> for Subscription<T> {
    fn take_sample(&self) -> ros2_client::ReadResult<Option<(T, MessageInfo)>> {
        self.take()
    }
}

impl<T: ros2_client::Message + 'static> Takes<T> for crate::rmw::Subscription<T> {
    fn take_sample(&self) -> ros2_client::ReadResult<Option<(T, MessageInfo)>> {
        self.take()
    }
}

/// The next sample of `sub` that decodes. A sample that does not (a peer's
/// malformed message: too short, another layout) is dropped and counted in
/// `dropped`, never the end of the node: the middleware moves past a sample
/// it could not decode, so the next take reads the next one.
pub fn take_valid<T>(sub: &impl Takes<T>, dropped: &mut u64) -> Option<(T, MessageInfo)> {
    // Bounded, so that a flood of bad samples cannot hold the caller here.
    for _ in 0..1024 {
        match sub.take_sample() {
            Ok(sample) => return sample,
            Err(_) => *dropped += 1,
        }
    }
    None
}

/// The drop counts at one moment ([`Drops::mark`]).
#[derive(Debug, Default, Clone)]
pub struct DropMark(BTreeMap<(Topic, &'static str), u64>);

/// Samples a node dropped, per topic and reason ("malformed sample", "a
/// second publisher", ...): counted, reported now and then, never the end
/// of the node.
#[derive(Debug, Default)]
pub struct Drops {
    counts: BTreeMap<(Topic, &'static str), u64>,
    total: u64,
    reported: u64,
}

impl Drops {
    /// The next sample of `sub` (on `topic`) that decodes; the ones that do
    /// not are counted as malformed.
    pub fn take<T>(&mut self, sub: &impl Takes<T>, topic: Topic) -> Option<(T, MessageInfo)> {
        let mut dropped = 0;
        let sample = take_valid(sub, &mut dropped);
        if dropped > 0 {
            *self.counts.entry((topic, "malformed sample")).or_default() += dropped;
            self.total += dropped;
        }
        sample
    }

    /// Counts one sample on `topic` dropped for `reason`.
    pub fn count(&mut self, topic: Topic, reason: &'static str) {
        *self.counts.entry((topic, reason)).or_default() += 1;
        self.total += 1;
    }

    /// Every count so far: (topic name, reason, count).
    pub fn counts(&self) -> Vec<(String, String, u64)> {
        self.counts_since(&DropMark::default())
    }

    /// Where the counts stand now, to ask later what came after
    /// ([`Drops::counts_since`]): what one evaluation dropped.
    pub fn mark(&self) -> DropMark {
        DropMark(self.counts.clone())
    }

    /// The counts added since `mark`: (topic name, reason, count), none zero.
    pub fn counts_since(&self, mark: &DropMark) -> Vec<(String, String, u64)> {
        self.counts
            .iter()
            .map(|(k, n)| (k, n - mark.0.get(k).copied().unwrap_or(0)))
            .filter(|(_, n)| *n > 0)
            .map(|((t, r), n)| (t.name(), r.to_string(), n))
            .collect()
    }

    /// Says (stderr and /rosout, through `tools`) what was dropped since
    /// the last report: at once the first time, then after each further
    /// 1000, so that a flood cannot flood the terminal too.
    pub fn warn_now_and_then(&mut self, tools: &NodeTools) {
        if self.total > self.reported && (self.reported == 0 || self.total - self.reported >= 1000) {
            self.warn(tools);
        }
    }

    /// Says what was dropped since the last report, if anything.
    pub fn warn(&mut self, tools: &NodeTools) {
        if self.total == self.reported {
            return;
        }
        let list: Vec<String> = self.counts.iter().map(|((t, r), n)| format!("{n} on {} ({r})", t.name())).collect();
        tools.warn(&format!("dropped samples so far: {}", list.join(", ")));
        self.reported = self.total;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_msgs::topics::RobotTopic;

    #[test]
    fn counts_since_a_mark_are_what_came_after_it() {
        let mut drops = Drops::default();
        let cmd = Topic::Robot(0, RobotTopic::MotorCmd);
        drops.count(cmd, "malformed sample");
        drops.count(Topic::SwarmCommands, "a robot twice");
        let mark = drops.mark();
        assert!(drops.counts_since(&mark).is_empty());
        drops.count(cmd, "malformed sample");
        drops.count(cmd, "malformed sample");
        drops.count(Topic::Robot(3, RobotTopic::Light), "malformed sample");
        assert_eq!(
            drops.counts_since(&mark),
            [
                ("/kilobot_0/motor_cmd".to_string(), "malformed sample".to_string(), 2),
                ("/kilobot_3/light".to_string(), "malformed sample".to_string(), 1),
            ]
        );
        // The counts since start still hold everything.
        assert_eq!(drops.counts().iter().map(|c| c.2).sum::<u64>(), 5);
    }
}
