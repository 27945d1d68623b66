//! `kilobots replay BAG --publish`: a bag played back on ROS 2 (DDS or
//! Zenoh), each message on its topic with the QoS the graph uses, paced by
//! its log time.

use crate::args::ReachArgs;
use crate::qos;
use crate::rmw::{Node, Publisher};
use crate::security::Role;
use crate::security::permissions::{Access, REPLAY_ENCLAVE, Robots};
use crate::wire_types::with_wire_type;
use crate::{Result, RosError, ctx};
use kilobot_bag::{BagError, BagReader};
use kilobot_msgs::WireType;
use kilobot_msgs::topics::{Delivery, Topic};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// A publisher of one of our types that takes CDR bytes.
trait CdrPublisher {
    fn publish_cdr(&self, data: &[u8]) -> Result<()>;
}

struct Typed<T: ros2_client::Message>(Publisher<T>);

impl<T: WireType + ros2_client::Message> CdrPublisher for Typed<T> {
    fn publish_cdr(&self, data: &[u8]) -> Result<()> {
        let msg: T = kilobot_msgs::cdr::decode(data).map_err(BagError::from)?;
        self.0.publish(msg).map_err(ctx("publishing"))
    }
}

/// A publisher of `ros_type` on `topic`, for every type a bag of ours holds.
fn cdr_publisher(node: &mut Node, topic: &str, ros_type: &str) -> Result<Box<dyn CdrPublisher>> {
    let delivery = Topic::parse(topic).map_or(Delivery::Stream, Topic::delivery);
    with_wire_type!(ros_type, T => {
        let p = node.publisher::<T>(topic, &qos::recording(delivery))?;
        Ok(Box::new(Typed(p)) as Box<dyn CdrPublisher>)
    }, else Err(RosError::Protocol(format!("{topic}: cannot replay type {ros_type}"))))
}

/// Every message of the bag on its topic, paced by its log time divided by
/// `rate` (0: as fast as possible), with /clock published from the log time
/// when the bag has no /clock of its own, as `ros2 bag play --clock` does.
/// Publishers are created first and given `settle` to match, since DDS
/// and Zenoh drop what is published before. Returns how many messages went out.
///
/// On the middleware `reach` names (its router served too with
/// `--zenoh-router`). Secured, it runs in the enclave /kilobots/replay (or
/// the one named), after checking that its permissions let it publish
/// every topic of the bag.
pub fn publish_bag(bag: &std::path::Path, rate: f64, settle: Duration, reach: &ReachArgs) -> Result<u64> {
    let reader = BagReader::open(bag)?;
    let info = kilobot_bag::inspect(bag)?;
    let security = reach.security()?;
    let enclave = security.enclave(REPLAY_ENCLAVE)?;
    if let Some(e) = &enclave {
        // What every node does, then the bag's own topics in place of the role's `rt/*`.
        let mut does = Role::Replay.accesses("", &Robots::All);
        does.retain(|a| !matches!(a, Access::Publish(t) if t == "rt/*"));
        does.extend(info.topics.iter().map(|(t, _, _)| Access::Publish(format!("rt{t}"))));
        does.push(Access::Publish(format!("rt{}", Topic::Clock.name())));
        e.check_allows(&does)?;
    }
    let (ctx, _router) = reach.participant(enclave.as_ref())?;
    let mut node = ctx.node("/", "kilobots_replay", false)?;
    let mut pubs = BTreeMap::new();
    for (topic, ty, _) in &info.topics {
        pubs.insert(topic.clone(), cdr_publisher(&mut node, topic, ty)?);
    }
    let clock_topic = Topic::Clock.name();
    let clock = match pubs.contains_key(&clock_topic) {
        true => None,
        false => Some(cdr_publisher(&mut node, &clock_topic, Topic::Clock.ros_type())?),
    };
    std::thread::sleep(settle);
    let start = Instant::now();
    let mut sent = 0u64;
    let mut last_clock = None;
    for m in reader.messages()? {
        let m = m?;
        if rate > 0.0 {
            let due = Duration::from_secs_f64(m.log_time.saturating_sub(info.start_ns) as f64 / 1e9 / rate);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if let Some(c) = &clock
            && last_clock != Some(m.log_time)
        {
            let t = kilobot_msgs::Clock { clock: kilobot_msgs::Time::of_nanos(m.log_time) };
            c.publish_cdr(&kilobot_msgs::cdr::encode(&t).map_err(BagError::from)?)?;
            last_clock = Some(m.log_time);
        }
        pubs[&m.topic].publish_cdr(&m.data)?;
        sent += 1;
    }
    // Give reliable readers a moment to fetch the last samples before the writers go.
    std::thread::sleep(settle);
    Ok(sent)
}
