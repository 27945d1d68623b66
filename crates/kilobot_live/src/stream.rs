//! One evaluation's traffic on a Foxglove server, tick by tick, as the
//! bag holds it: the evaluation run again from its seed
//! ([`kilobot_ros::record::evaluation_traffic`]) at a pace a person can
//! follow, or a running simulator node's ticks as it steps them
//! ([`LiveTap`]).

use crate::server::{LiveError, LiveServer};
use kilobot_controller::MotorCommand;
use kilobot_evolve::generation::ShownEvaluation;
use kilobot_evolve::{Cancel, EvolveError, ExperimentConfig, Setting};
use kilobot_msgs::topics::{RobotTopic, Topic};
use kilobot_ros::record::{TickTraffic, evaluation_traffic};
use kilobot_ros::traffic;
use kilobot_sim::Simulation;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The names of the topics one tick goes out on, made once.
pub struct TickTopics {
    clock: String,
    poses: String,
    lights: String,
    markers: String,
    /// Robot i's light, neighbours and motor_cmd at index i.
    robots: Vec<[String; 3]>,
}

impl TickTopics {
    pub fn of(robots: usize) -> TickTopics {
        TickTopics {
            clock: Topic::Clock.name(),
            poses: Topic::Poses.name(),
            lights: Topic::Lights.name(),
            markers: Topic::Markers.name(),
            robots: (0..robots).map(|i| RobotTopic::ALL.map(|r| Topic::Robot(i, r).name())).collect(),
        }
    }
}

/// Advertises every topic a bag of `robots` robots holds, /ga/generation
/// last (a client that waits for it then knows every other channel).
pub fn advertise_all(server: &LiveServer, robots: usize) -> Result<(), LiveError> {
    let mut topics = Topic::of_graph(robots);
    topics.sort_by_key(|&t| t == Topic::Generation);
    for t in topics {
        server.advertise(&t.name(), t.ros_type())?;
    }
    Ok(())
}

/// One tick's messages, in the order the simulator node publishes them;
/// the tick's time becomes the server's (every [`crate::server::TIME_EVERY`],
/// and at once when `last`).
pub fn publish_tick(
    server: &LiveServer,
    topics: &TickTopics,
    m: &TickTraffic<'_>,
    last: bool,
) -> Result<(), LiveError> {
    let t = m.time_ns;
    server.set_time(t, last);
    server.publish(&topics.clock, t, &m.state.clock)?;
    server.publish(&topics.poses, t, &m.state.poses)?;
    server.publish(&topics.lights, t, &m.state.lights)?;
    if let Some(now) = &m.state.markers {
        server.publish(&topics.markers, t, now)?;
    }
    for ((s, c), [light, neighbours, motor_cmd]) in m.sensors.iter().zip(m.commands).zip(&topics.robots) {
        server.publish(light, t, &traffic::light_reading(m.tick, s))?;
        server.publish(neighbours, t, &traffic::neighbours(m.tick, s))?;
        server.publish(motor_cmd, t, &traffic::motor_command(m.tick, c))?;
    }
    Ok(())
}

/// Why a stream ended before its last tick.
#[derive(Debug)]
pub enum Stop {
    /// The run's stop flag.
    Cancelled,
    Live(LiveError),
    /// The evaluation could not be run again.
    Evaluation(EvolveError),
}

impl From<LiveError> for Stop {
    fn from(e: LiveError) -> Stop {
        Stop::Live(e)
    }
}

impl From<EvolveError> for Stop {
    fn from(e: EvolveError) -> Stop {
        Stop::Evaluation(e)
    }
}

/// How an evaluation is streamed.
pub struct Pace<'a> {
    /// Simulated seconds per wall-clock second; None: as fast as it goes.
    pub rate: Option<f64>,
    pub cancel: &'a Cancel,
}

/// Streams `shown` (of `setting`), run again from its seed, at global
/// ticks from `start`; `between(tick)` runs before each tick goes out (to
/// publish what else came meanwhile).
#[allow(clippy::too_many_arguments)]
pub fn stream_evaluation(
    server: &LiveServer,
    topics: &TickTopics,
    cfg: &ExperimentConfig,
    setting: Setting,
    shown: &ShownEvaluation,
    start: u64,
    pace: &Pace<'_>,
    mut between: impl FnMut(u64) -> Result<(), LiveError>,
) -> Result<(), Stop> {
    let began = Instant::now();
    let tick_s = cfg.sim.tick_s;
    let end = start + cfg.sim.ticks;
    evaluation_traffic(cfg, setting, shown, start, |m: &TickTraffic<'_>| {
        if pace.cancel.is_cancelled() {
            return Err(Stop::Cancelled);
        }
        if let Some(rate) = pace.rate {
            let due = Duration::from_secs_f64((m.tick - start) as f64 * tick_s / rate);
            if let Some(wait) = due.checked_sub(began.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        between(m.tick)?;
        publish_tick(server, topics, m, m.tick + 1 == end)?;
        Ok(())
    })
}

/// A simulator node's ticks on a Foxglove server, as the node steps them
/// (`kilobot_sim_node --foxglove`). Nothing is encoded for a topic no
/// client subscribes to.
pub struct LiveTap {
    server: Arc<LiveServer>,
    topics: TickTopics,
    tick_s: f64,
}

impl LiveTap {
    /// A tap for a simulator of `cfg`, its topics advertised, the arena latched.
    pub fn new(server: Arc<LiveServer>, cfg: &ExperimentConfig) -> Result<LiveTap, LiveError> {
        let robots = cfg.sim.robots.count;
        advertise_all(&server, robots)?;
        server.publish_latched(&Topic::Arena.name(), 0, &traffic::arena(cfg.sim.arena.size_m))?;
        Ok(LiveTap { server, topics: TickTopics::of(robots), tick_s: cfg.sim.tick_s })
    }
}

impl kilobot_ros::sim_node::TickTap for LiveTap {
    fn tick(&mut self, tick: u64, sim: &mut Simulation, commands: &[MotorCommand]) {
        if self.server.clients() == 0 {
            return;
        }
        let sensors = sim.sense().to_vec();
        let m = TickTraffic {
            tick,
            time_ns: kilobot_msgs::tick_ns(tick, self.tick_s),
            state: traffic::tick_state(sim, tick),
            sensors: &sensors,
            commands,
        };
        // A message that cannot be encoded is a bug of ours, not the run's: the lockstep goes on.
        let _ = publish_tick(&self.server, &self.topics, &m, false);
    }

    fn diagnostics(&mut self, msg: &kilobot_msgs::Diagnostics) {
        let _ = self.server.publish(&Topic::Diagnostics.name(), kilobot_msgs::tick_ns(msg.tick, self.tick_s), msg);
    }
}
