//! The simulator node: the pure `Simulation` behind topics and services,
//! stepping in lockstep with the controllers.

use crate::endpoint::{self, DropMark, Drops};
use crate::introspect::{self, NodeTools, Param};
use crate::qos;
use crate::rmw::{Context, Node, Publisher, Server, Subscription, Waiter};
use crate::traffic;
use crate::{Result, RosError, ctx};
use kilobot_controller::MotorCommand;
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Namespace, RobotTopic, Topic};
use kilobot_sim::{EvaluationSeed, Simulation};
use ros2_client::Gid;
use rustdds::mio1::Token;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod health;
mod io;
mod lockstep;
mod options;
mod realtime;

pub use options::SimNodeOptions;
use options::parameters;

use lockstep::Abort;

/// Why a reset request was refused (the answer says it; the node goes on).
#[derive(Debug, thiserror::Error)]
enum ResetError {
    #[error("scenario: not a scenario: {0}")]
    Scenario(#[from] serde_yaml::Error),
    #[error(transparent)]
    Config(#[from] kilobot_sim::ConfigError),
    #[error(transparent)]
    Placement(#[from] kilobot_sim::PlacementError),
}

struct Robot {
    light: Publisher<wire::LightReading>,
    neighbours: Publisher<wire::Neighbours>,
    motor_cmd: Subscription<wire::MotorCommand>,
    /// Someone reads this robot's own topics: publish them (else they cost nothing).
    wants_light: bool,
    wants_neighbours: bool,
    /// The writer whose commands drive this robot in this evaluation.
    driver: Option<Gid>,
}

/// Which of the shared streams someone reads (refreshed from discovery).
#[derive(Default)]
struct Listeners {
    clock: bool,
    poses: bool,
    markers: bool,
    lights: bool,
    swarm: bool,
}

/// Tokens: per robot i its motor_cmd (i); the swarm commands after them.
fn swarm_token(robots: usize) -> Token {
    Token(robots)
}

/// The simulator node. Build it with [`SimNode::new`], then [`SimNode::spin`].
pub struct SimNode {
    context: Context,
    _node: Node,
    /// Parameters and /rosout.
    tools: NodeTools,
    sim: Simulation,
    opts: SimNodeOptions,
    robots: Vec<Robot>,
    clock: Publisher<wire::Clock>,
    poses: Publisher<wire::PoseArray>,
    markers: Publisher<wire::MarkerArray>,
    lights: Publisher<wire::Lights>,
    diagnostics: Publisher<wire::Diagnostics>,
    heartbeat: Publisher<wire::Diagnostics>,
    heartbeat_at: Instant,
    /// Announces this worker on /kilobots/workers with every heartbeat.
    workers: Publisher<wire::Worker>,
    announced_at: Instant,
    /// Evaluations answered successfully since the node started.
    evaluations: u64,
    swarm_readings: Publisher<wire::SwarmReadings>,
    swarm_commands: Subscription<wire::SwarmCommands>,
    /// Kept alive so that late joiners still get the latched arena.
    _arena: Publisher<wire::MarkerArray>,
    reset: Server<wire::ResetRequest, wire::ResetResponse>,
    evaluate: Server<wire::EvaluateRequest, wire::EvaluateResponse>,
    /// Wakes for the robots' and the swarm's commands.
    waiter: Waiter,
    listeners: Listeners,
    listeners_at: Instant,
    /// Ticks since the node started: the clock never goes back, so a bag of
    /// several evaluations plays as one timeline, and a late command from an
    /// earlier evaluation can never be taken for a current one.
    tick: u64,
    /// The last evaluation that succeeded, so that a repeated request (a
    /// client resending the same call, same `call_id`, before it saw the
    /// answer) gets the same answer, not a rerun. Another call id is another
    /// evaluation (the same seed with other LUTs, as clonal evaluation asks
    /// for). A failed one is run again when asked again (the GA repeats an
    /// evaluation that lost its controllers).
    last: Option<(wire::EvaluateRequest, wire::EvaluateResponse)>,
    commands: Vec<MotorCommand>,
    got: Vec<bool>,
    /// Which subscriptions the last wake-up named (robot i's motor_cmd at i, the swarm commands last).
    woken: Vec<bool>,
    readings: wire::SwarmReadings,
    drops: Drops,
    /// The drop counts when the evaluation in hand began.
    evaluation_drops: DropMark,
    /// What DDS Security had refused at the last report.
    security_reported: rustdds::SecurityRejections,
    /// Who else sees each tick (a live view beside DDS), if anyone.
    tap: Option<Box<dyn TickTap>>,
}

/// Sees what the simulator node publishes, as it publishes it, beside DDS:
/// a live view (a Foxglove server) that must never slow the lockstep for
/// long nor change what is stepped.
pub trait TickTap: Send {
    /// The tick `tick` (the node's clock) about to be stepped: the world
    /// before the step, the readings the robots got, the commands it steps with.
    fn tick(&mut self, tick: u64, sim: &mut Simulation, commands: &[MotorCommand]);
    /// What the node sent on /kilobots/diagnostics.
    fn diagnostics(&mut self, _msg: &wire::Diagnostics) {}
}

impl SimNode {
    /// Shows every tick to `tap` too, from the next tick on.
    pub fn set_tap(&mut self, tap: Box<dyn TickTap>) {
        self.tap = Some(tap);
    }

    /// Hands the tick about to be stepped to the tap, if any.
    pub(super) fn tap_tick(&mut self) {
        if let Some(tap) = self.tap.as_mut() {
            tap.tick(self.tick, &mut self.sim, &self.commands);
        }
    }

    /// The simulator of `sim` on `context`'s middleware (a DDS context
    /// converts: `SimNode::new(&dds_context, ...)`).
    pub fn new(context: impl Into<Context>, sim: Simulation, opts: SimNodeOptions) -> Result<SimNode> {
        let context: Context = context.into();
        let ns = opts.namespace.clone();
        let mut node = context.node(&endpoint::node_namespace(&ns, "/"), "kilobot_sim", true)?;
        let tools = NodeTools::new(&mut node, "kilobot_sim", parameters(&sim, &opts))?;
        let n = sim.robot_count();
        let mut waiter = Waiter::new(n + 64)?;
        let mut robots = Vec::with_capacity(n);
        for i in 0..n {
            let t = |r| Topic::Robot(i, r);
            let light = publisher(&mut node, &ns, t(RobotTopic::Light))?;
            let neighbours = publisher(&mut node, &ns, t(RobotTopic::Neighbours))?;
            let mut motor_cmd = subscription(&mut node, &ns, t(RobotTopic::MotorCmd))?;
            waiter.register(&mut motor_cmd, Token(i))?;
            robots.push(Robot {
                light,
                neighbours,
                motor_cmd,
                wants_light: false,
                wants_neighbours: false,
                driver: None,
            });
        }
        let mut swarm_commands = subscription(&mut node, &ns, Topic::SwarmCommands)?;
        waiter.register(&mut swarm_commands, swarm_token(n))?;
        let swarm_readings = publisher(&mut node, &ns, Topic::SwarmReadings)?;
        let clock = publisher(&mut node, &ns, Topic::Clock)?;
        let poses = publisher(&mut node, &ns, Topic::Poses)?;
        let markers = publisher(&mut node, &ns, Topic::Markers)?;
        let lights = publisher(&mut node, &ns, Topic::Lights)?;
        let diagnostics = publisher(&mut node, &ns, Topic::Diagnostics)?;
        let heartbeat = publisher(&mut node, &ns, Topic::Heartbeat)?;
        let arena: Publisher<wire::MarkerArray> = publisher(&mut node, &ns, Topic::Arena)?;
        let workers = publisher(&mut node, &ns, Topic::Workers)?;
        let lock = qos::of(topics::Delivery::Lockstep);
        let services = ns.resolve(topics::SIMULATOR_NAMESPACE);
        let reset = node.server::<wire::Reset>(&services, topics::RESET, &lock)?;
        let evaluate = node.server::<wire::Evaluate>(&services, topics::EVALUATE, &lock)?;
        arena.publish(traffic::arena(sim.config().arena.size_m)).map_err(ctx("publishing the arena"))?;
        Ok(SimNode {
            context,
            _arena: arena,
            _node: node,
            tools,
            sim,
            opts,
            robots,
            clock,
            poses,
            markers,
            lights,
            diagnostics,
            heartbeat,
            heartbeat_at: Instant::now(),
            workers,
            announced_at: Instant::now() - Duration::from_secs(1),
            evaluations: 0,
            swarm_readings,
            swarm_commands,
            reset,
            evaluate,
            waiter,
            listeners: Listeners::default(),
            listeners_at: Instant::now(),
            tick: 0,
            last: None,
            commands: vec![MotorCommand::STOP; n],
            got: vec![false; n],
            woken: vec![true; n + 1],
            readings: wire::SwarmReadings::default(),
            drops: Drops::default(),
            evaluation_drops: DropMark::default(),
            security_reported: rustdds::SecurityRejections::default(),
            tap: None,
        })
    }

    /// Serves reset and evaluate requests until `stop` is set.
    pub fn spin(&mut self, stop: &Arc<AtomicBool>) -> Result<()> {
        while !stop.load(Ordering::Relaxed) {
            if !self.serve_once()? {
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        Ok(())
    }

    /// Answers at most one pending request of each service; true if any came.
    pub fn serve_once(&mut self) -> Result<bool> {
        let mut any = false;
        if self.announced_at.elapsed() >= Duration::from_secs(1) {
            self.announce(false);
        }
        if let Some((id, req)) = self.take_request_reset() {
            any = true;
            self.serve_reset(id, &req);
        }
        loop {
            let request = match self.evaluate.receive_request() {
                Ok(r) => r,
                Err(_) => {
                    // A request that does not decode carries no id to answer.
                    self.drops.count(Topic::Diagnostics, "malformed evaluate request");
                    continue;
                }
            };
            let Some((id, req)) = request else { break };
            any = true;
            let resp = match &self.last {
                Some((r, resp)) if *r == req && req.call_id != 0 => resp.clone(),
                _ => {
                    let resp = self.run_evaluation(&req);
                    self.evaluations += u64::from(resp.success);
                    self.last = resp.success.then(|| (req, resp.clone()));
                    resp
                }
            };
            // An answer that cannot go out now is asked for again (the client repeats).
            if let Err(e) = self.evaluate.send_response(id, resp) {
                self.tools.warn(&format!("answering evaluate: {e}"));
            }
            break;
        }
        self.drops.warn_now_and_then(&self.tools);
        Ok(any)
    }

    /// The next reset request that decodes (the others are counted).
    fn take_request_reset(&mut self) -> Option<(ros2_client::RmwRequestId, wire::ResetRequest)> {
        loop {
            match self.reset.receive_request() {
                Ok(r) => return r,
                Err(_) => self.drops.count(Topic::Diagnostics, "malformed reset request"),
            }
        }
    }

    /// Applies a reset request and answers it: in lockstep and in real
    /// time alike, its scenario (if any) holds for every later evaluation.
    fn serve_reset(&mut self, id: ros2_client::RmwRequestId, req: &wire::ResetRequest) {
        let resp = match self.reset_to(req) {
            Ok(()) => wire::ResetResponse { success: true, message: String::new() },
            Err(e) => wire::ResetResponse { success: false, message: e.to_string() },
        };
        if let Err(e) = self.reset.send_response(id, resp) {
            self.tools.warn(&format!("answering reset: {e}"));
        }
    }

    /// Reset: a new scenario if one is given, then a fresh placement.
    fn reset_to(&mut self, req: &wire::ResetRequest) -> std::result::Result<(), ResetError> {
        if !req.scenario.trim().is_empty() {
            let scenario: kilobot_sim::Scenario = serde_yaml::from_str(&req.scenario)?;
            self.sim.set_scenario(scenario)?;
        }
        self.last = None;
        Ok(self.sim.reset(EvaluationSeed { trial_seed: req.trial_seed, index: req.evaluation_index })?)
    }

    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }
}

/// A subscription to `topic` in namespace `ns` with its table QoS.
fn subscription<T: wire::WireType + ros2_client::Message>(
    node: &mut Node,
    ns: &Namespace,
    topic: Topic,
) -> Result<Subscription<T>> {
    node.subscription(&topic.name_in(ns), &qos::of(topic.delivery()))
}

/// A publisher of `topic` in namespace `ns` with its table QoS.
fn publisher<T: wire::WireType + ros2_client::Message>(
    node: &mut Node,
    ns: &Namespace,
    topic: Topic,
) -> Result<Publisher<T>> {
    node.publisher(&topic.name_in(ns), &qos::of(topic.delivery()))
}
