//! Recording what crosses the graph (DDS or Zenoh) into a bag: [`Recorder`] subscribes to
//! topics and writes each message, as received, at its own sim time (the
//! swarm fast path's bulk messages written as the per-robot messages they
//! stand for, so that a bag does not depend on the path that carried them);
//! [`LiveRecording`] runs one beside a live graph, switching the lockstep
//! traffic on and off per generation as the record mode asks.

use crate::endpoint;
use crate::graph::GraphOptions;
use crate::qos;
use crate::rmw::{Node, Subscription};
use crate::traffic;
use crate::wire_types::{Stamped, with_wire_type};
use crate::{Result, RosError};
use kilobot_bag::{Bag, RecordMode};
use kilobot_evolve::ExperimentConfig;
use kilobot_msgs::WireType;
use kilobot_msgs::topics::{RobotTopic, Topic};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A subscription that hands over what it received as CDR bytes, with the
/// message's own sim time when it carries one.
trait CdrTake: Send {
    fn take_cdr(&self, tick_s: f64) -> Result<Option<(Vec<u8>, Option<u64>)>>;
}

struct TypedSub<T: ros2_client::Message + 'static>(Subscription<T>);

impl<T: Stamped + ros2_client::Message> CdrTake for TypedSub<T> {
    fn take_cdr(&self, tick_s: f64) -> Result<Option<(Vec<u8>, Option<u64>)>> {
        // A sample that does not decode is not ours (a peer's other layout): not recorded.
        let mut dropped = 0;
        match crate::endpoint::take_valid(&self.0, &mut dropped) {
            None => Ok(None),
            Some((msg, _)) => {
                let data = kilobot_msgs::cdr::encode(&msg).map_err(kilobot_bag::BagError::from)?;
                Ok(Some((data, msg.sim_ns(tick_s))))
            }
        }
    }
}

fn cdr_subscription(node: &mut Node, topic: &str, ros_type: &str) -> Result<Box<dyn CdrTake>> {
    let delivery = Topic::parse(topic).map_or(kilobot_msgs::topics::Delivery::Stream, Topic::delivery);
    with_wire_type!(ros_type, T => {
        let sub = node.subscription::<T>(topic, &qos::recording(delivery))?;
        Ok(Box::new(TypedSub(sub)) as Box<dyn CdrTake>)
    }, else Err(RosError::Protocol(format!("{topic}: cannot record type {ros_type}"))))
}

/// A swarm fast path topic, recorded as the per-robot topics it carries.
enum Bulk {
    Readings(Subscription<kilobot_msgs::SwarmReadings>),
    Commands(Subscription<kilobot_msgs::SwarmCommands>),
}

impl Bulk {
    /// Writes everything that has arrived into `bag` as per-robot messages
    /// (or reads and drops it when not `record`); returns how many bulk
    /// messages came.
    fn drain(&self, bag: &mut Bag, tick_s: f64, robots: usize, record: bool) -> Result<usize> {
        let mut dropped = 0;
        let mut n = 0;
        match self {
            Bulk::Readings(sub) => {
                while let Some((m, _)) = endpoint::take_valid(sub, &mut dropped) {
                    n += 1;
                    let Ok(sensors) = traffic::readings_of(&m) else { continue };
                    let ns = kilobot_msgs::tick_ns(m.tick, tick_s);
                    for (i, s) in sensors.iter().enumerate().filter(|_| record) {
                        bag.write(&Topic::Robot(i, RobotTopic::Light).name(), ns, &traffic::light_reading(m.tick, s))?;
                        bag.write(
                            &Topic::Robot(i, RobotTopic::Neighbours).name(),
                            ns,
                            &traffic::neighbours(m.tick, s),
                        )?;
                    }
                }
            }
            Bulk::Commands(sub) => {
                while let Some((m, _)) = endpoint::take_valid(sub, &mut dropped) {
                    n += 1;
                    let Ok(list) = traffic::commands_of(&m, robots) else { continue };
                    let ns = kilobot_msgs::tick_ns(m.tick, tick_s);
                    for (i, c) in list.into_iter().filter(|_| record) {
                        bag.write(
                            &Topic::Robot(i, RobotTopic::MotorCmd).name(),
                            ns,
                            &traffic::motor_command(m.tick, &c),
                        )?;
                    }
                }
            }
        }
        Ok(n)
    }
}

/// One recorded topic.
struct Recorded {
    name: String,
    ros_type: String,
    /// Whether a record mode may switch it off (see `Topic::is_traffic`).
    traffic: bool,
    sub: Box<dyn CdrTake>,
}

/// Records what crosses the graph on `topics` into a bag: each message with its
/// own sim time where it carries one (a tick or a stamp), else the last
/// /clock seen. What a live graph or a replay publishes, as received.
pub struct Recorder {
    _node: Node,
    subs: Vec<Recorded>,
    bulk: Vec<Bulk>,
    robots: usize,
    bag: Bag,
    tick_s: f64,
    clock_ns: u64,
    /// When set and false, lockstep traffic is read and dropped.
    pub traffic: Option<Arc<AtomicBool>>,
}

impl Recorder {
    /// Subscribes to `topics` (name, ROS type) through `ctx` (a DDS or a
    /// Zenoh context) and creates the bag in `bag_dir`. The swarm topics
    /// among them are written as the per-robot topics they carry, of a
    /// graph of `robots` robots.
    pub fn new(
        ctx: impl Into<crate::rmw::Context>,
        topics: &[(String, String)],
        bag_dir: &std::path::Path,
        config_yaml: &str,
        tick_s: f64,
        robots: usize,
    ) -> Result<Recorder> {
        let mut node = ctx.into().node("/", "kilobots_recorder", false)?;
        let mut subs = Vec::new();
        let mut bulk = Vec::new();
        for (name, ros_type) in topics {
            let swarm = Topic::parse(name).filter(|t| matches!(t, Topic::SwarmReadings | Topic::SwarmCommands));
            if let Some(t) = swarm {
                let q = qos::recording(t.delivery());
                bulk.push(match t {
                    Topic::SwarmReadings => Bulk::Readings(node.subscription(name, &q)?),
                    _ => Bulk::Commands(node.subscription(name, &q)?),
                });
                continue;
            }
            let traffic = Topic::parse(name).is_none_or(Topic::is_traffic);
            let sub = cdr_subscription(&mut node, name, ros_type)?;
            subs.push(Recorded { name: name.clone(), ros_type: ros_type.clone(), traffic, sub });
        }
        let bag = Bag::create(bag_dir, config_yaml, topics.len())?;
        Ok(Recorder { _node: node, subs, bulk, robots, bag, tick_s, clock_ns: 0, traffic: None })
    }

    /// Writes everything that has arrived; returns how many messages.
    pub fn drain(&mut self) -> Result<usize> {
        let mut n = 0;
        let recording_traffic = self.traffic.as_ref().is_none_or(|t| t.load(Ordering::Relaxed));
        for r in &self.subs {
            while let Some((data, time)) = r.sub.take_cdr(self.tick_s)? {
                if r.ros_type == kilobot_msgs::Clock::ROS_TYPE {
                    self.clock_ns = time.unwrap_or(self.clock_ns);
                }
                if r.traffic && !recording_traffic {
                    continue;
                }
                self.bag.write_cdr(&r.name, &r.ros_type, time.unwrap_or(self.clock_ns), &data)?;
                n += 1;
            }
        }
        for b in &self.bulk {
            n += b.drain(&mut self.bag, self.tick_s, self.robots, recording_traffic)?;
        }
        Ok(n)
    }

    /// Writes a message this process publishes itself straight into the
    /// bag, at the sim time last seen on /clock.
    pub fn write_direct<T: WireType>(&mut self, topic: Topic, msg: &T) -> Result<()> {
        self.drain()?;
        Ok(self.bag.write(&topic.name(), self.clock_ns, msg)?)
    }

    /// Writes the summary and metadata.yaml.
    pub fn finish(mut self) -> Result<()> {
        self.drain()?;
        Ok(self.bag.finish()?)
    }
}

/// What a recording of a live graph of `robots` robots subscribes to: every
/// topic of the graph but the GA's own (written directly, see
/// [`LiveRecording::write_direct`]), the readings from the swarm message
/// (which the simulator always publishes; subscribing to each robot's too
/// would make it publish those as well, and record them twice), each
/// robot's commands from its own topic and from the swarm commands.
pub fn live_topics(robots: usize) -> Vec<(String, String)> {
    Topic::of_graph(robots)
        .into_iter()
        .filter(|t| {
            !matches!(
                t,
                Topic::Generation
                    | Topic::Population
                    | Topic::Robot(_, RobotTopic::Light)
                    | Topic::Robot(_, RobotTopic::Neighbours)
            )
        })
        .chain([Topic::SwarmReadings, Topic::SwarmCommands])
        .map(|t| (t.name(), t.ros_type().to_string()))
        .collect()
}

/// Records a running graph's traffic into a bag, as it crosses DDS or Zenoh: the GA
/// statistics and LUTs always, the lockstep traffic only in the
/// generations the record mode names (switched between generations).
pub struct LiveRecording {
    recorder: Arc<Mutex<Recorder>>,
    traffic: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
    mode: RecordMode,
}

fn poisoned<T>(_: T) -> RosError {
    RosError::Protocol("the recorder thread panicked".into())
}

impl LiveRecording {
    /// Starts recording into `bag_dir` on `graph`'s middleware; None when
    /// `mode` records nothing. Over DDS secured with the recorder's enclave
    /// (/kilobots/recorder) when the graph is.
    pub fn start(
        cfg: &ExperimentConfig,
        graph: &GraphOptions,
        mode: &RecordMode,
        bag_dir: &std::path::Path,
    ) -> Result<Option<LiveRecording>> {
        if *mode == RecordMode::None {
            return Ok(None);
        }
        let ctx = graph.recorder_participant()?;
        let robots = cfg.sim.robots.count;
        let mut rec = Recorder::new(&ctx, &live_topics(robots), bag_dir, &cfg.to_yaml(), cfg.sim.tick_s, robots)?;
        let traffic = Arc::new(AtomicBool::new(false));
        rec.traffic = Some(traffic.clone());
        let recorder = Arc::new(Mutex::new(rec));
        let stop = Arc::new(AtomicBool::new(false));
        let (r, s) = (recorder.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let _ctx = ctx;
            while !s.load(Ordering::Relaxed) {
                let n = r
                    .lock()
                    .map(|mut r| {
                        r.drain().unwrap_or_else(|e| {
                            eprintln!("warning: recording: {e}");
                            0
                        })
                    })
                    .unwrap_or(0);
                if n == 0 {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
            }
        });
        Ok(Some(LiveRecording { recorder, traffic, stop, thread: Some(thread), mode: mode.clone() }))
    }

    /// Called before generation `g` starts: lets the previous generation's
    /// last messages arrive and drains them, then switches traffic recording
    /// on or off for generation g.
    pub fn before_generation(&self, g: usize, generations: usize) -> Result<()> {
        std::thread::sleep(std::time::Duration::from_millis(100));
        self.recorder.lock().map_err(poisoned)?.drain()?;
        self.traffic.store(g < generations && self.mode.traffic_of(g, generations), Ordering::Relaxed);
        Ok(())
    }

    /// Writes a message this process publishes itself (the GA's statistics
    /// and LUTs) straight into the bag, at the sim time last seen on /clock:
    /// it cannot be lost to a subscription that has not matched yet.
    pub fn write_direct<T: WireType>(&self, topic: Topic, msg: &T) -> Result<()> {
        self.recorder.lock().map_err(poisoned)?.write_direct(topic, msg)
    }

    /// Stops recording and writes the bag's summary and metadata.yaml.
    pub fn finish(mut self) -> Result<()> {
        std::thread::sleep(std::time::Duration::from_millis(200));
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().map_err(poisoned)?;
        }
        let rec =
            Arc::try_unwrap(self.recorder).map_err(|_| RosError::Protocol("the recorder is still in use".into()))?;
        rec.into_inner().map_err(poisoned)?.finish()
    }
}
