//! The simulator node: the pure `Simulation` behind topics and services,
//! stepping in lockstep with the controllers.

use crate::endpoint::{self, topic};
use crate::qos;
use crate::traffic;
use crate::{Result, RosError, ctx};
use kilobot_controller::MotorCommand;
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, RobotTopic, Topic};
use kilobot_sim::{EvaluationSeed, Simulation};
use ros2_client::{Context, Node, Publisher, Server, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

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

/// How the simulator waits for the controllers.
#[derive(Clone, Debug)]
pub struct SimNodeOptions {
    /// After this long without a robot's command for the current tick, its
    /// motors are zero for that tick and the tick counts as missed (2 s).
    pub tick_timeout: Duration,
    /// At the first tick of an evaluation the readings are re-sent every
    /// `handshake_resend` until every robot has answered (100 ms) ...
    pub handshake_resend: Duration,
    /// ... for at most this long, then the evaluation fails (30 s).
    pub handshake_timeout: Duration,
    /// A digest of the simulation config this node runs; an evaluate
    /// request that names another is refused (empty: no check).
    pub fingerprint: String,
}

impl Default for SimNodeOptions {
    fn default() -> Self {
        SimNodeOptions {
            tick_timeout: Duration::from_secs(2),
            handshake_resend: Duration::from_millis(100),
            handshake_timeout: Duration::from_secs(30),
            fingerprint: String::new(),
        }
    }
}

struct Robot {
    light: Publisher<wire::LightReading>,
    neighbours: Publisher<wire::Neighbours>,
    motor_cmd: Subscription<wire::MotorCommand>,
    /// Malformed samples dropped from `motor_cmd`, and how many were reported.
    dropped: u64,
    reported: u64,
}

/// The simulator node. Build it with [`SimNode::new`], then [`SimNode::spin`].
pub struct SimNode {
    _node: Node,
    sim: Simulation,
    opts: SimNodeOptions,
    robots: Vec<Robot>,
    clock: Publisher<wire::Clock>,
    poses: Publisher<wire::PoseArray>,
    markers: Publisher<wire::MarkerArray>,
    lights: Publisher<wire::Lights>,
    diagnostics: Publisher<wire::Diagnostics>,
    /// Kept alive so that late joiners still get the latched arena.
    _arena: Publisher<wire::MarkerArray>,
    reset: Server<wire::ResetRequest, wire::ResetResponse>,
    evaluate: Server<wire::EvaluateRequest, wire::EvaluateResponse>,
    poll: Poll,
    /// Ticks since the node started: the clock never goes back, so a bag of
    /// several evaluations plays as one timeline, and a late command from an
    /// earlier evaluation can never be taken for a current one.
    tick: u64,
    /// The last evaluation answered, so that a repeated request (a client
    /// retrying before it saw the server) gets the same answer, not a rerun.
    last: Option<(wire::EvaluateRequest, wire::EvaluateResponse)>,
    commands: Vec<MotorCommand>,
}

impl SimNode {
    pub fn new(context: &Context, sim: Simulation, opts: SimNodeOptions) -> Result<SimNode> {
        let mut node = endpoint::node(context, "/", "kilobot_sim")?;
        let poll = Poll::new().map_err(ctx("mio poll"))?;
        let mut robots = Vec::with_capacity(sim.robot_count());
        for i in 0..sim.robot_count() {
            let t = |r| Topic::Robot(i, r);
            let light = publisher(&mut node, t(RobotTopic::Light))?;
            let neighbours = publisher(&mut node, t(RobotTopic::Neighbours))?;
            let cmd = t(RobotTopic::MotorCmd);
            let dds = topic(&mut node, cmd, &qos::of(cmd.delivery()))?;
            let mut motor_cmd = node.create_subscription(&dds, None).map_err(ctx("motor_cmd subscription"))?;
            poll.registry()
                .register(&mut motor_cmd, Token(i), Interest::READABLE)
                .map_err(ctx("registering a subscription"))?;
            robots.push(Robot { light, neighbours, motor_cmd, dropped: 0, reported: 0 });
        }
        let clock = publisher(&mut node, Topic::Clock)?;
        let poses = publisher(&mut node, Topic::Poses)?;
        let markers = publisher(&mut node, Topic::Markers)?;
        let lights = publisher(&mut node, Topic::Lights)?;
        let diagnostics = publisher(&mut node, Topic::Diagnostics)?;
        let arena: Publisher<wire::MarkerArray> = publisher(&mut node, Topic::Arena)?;
        let lock = qos::of(topics::Delivery::Lockstep);
        let reset = endpoint::server::<wire::Reset>(&mut node, topics::SIMULATOR_NAMESPACE, topics::RESET, &lock)?;
        let evaluate =
            endpoint::server::<wire::Evaluate>(&mut node, topics::SIMULATOR_NAMESPACE, topics::EVALUATE, &lock)?;
        let n = sim.robot_count();
        arena.publish(traffic::arena(sim.config().arena.size_m)).map_err(ctx("publishing the arena"))?;
        Ok(SimNode {
            _arena: arena,
            _node: node,
            sim,
            opts,
            robots,
            clock,
            poses,
            markers,
            lights,
            diagnostics,
            reset,
            evaluate,
            poll,
            tick: 0,
            last: None,
            commands: vec![MotorCommand::STOP; n],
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
        if let Some((id, req)) = self.reset.receive_request().map_err(ctx("reading a reset request"))? {
            any = true;
            let resp = match self.sim.reset(EvaluationSeed { trial_seed: req.trial_seed, index: req.evaluation_index })
            {
                Ok(()) => wire::ResetResponse { success: true, message: String::new() },
                Err(e) => wire::ResetResponse { success: false, message: e.to_string() },
            };
            self.reset.send_response(id, resp).map_err(ctx("answering reset"))?;
        }
        if let Some((id, req)) = self.evaluate.receive_request().map_err(ctx("reading an evaluate request"))? {
            any = true;
            let resp = match &self.last {
                Some((r, resp)) if *r == req => resp.clone(),
                _ => {
                    let resp = self.run_evaluation(&req);
                    self.last = Some((req, resp.clone()));
                    resp
                }
            };
            self.evaluate.send_response(id, resp).map_err(ctx("answering evaluate"))?;
        }
        Ok(any)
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

    /// Free-running demo mode: one tick per `tick_s` of wall-clock time,
    /// each robot driving with the last command it sent (whatever its tick),
    /// a new evaluation (next index) after the last tick; reset requests
    /// are served in between. Runs until `stop` is set.
    pub fn run_realtime(&mut self, trial_seed: u64, stop: &Arc<AtomicBool>) -> Result<()> {
        let period = Duration::from_secs_f64(self.sim.config().tick_s);
        let mut index = 0;
        self.sim.reset(EvaluationSeed { trial_seed, index }).map_err(ctx("placing the robots"))?;
        let mut next = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            if self.sim.tick() >= self.sim.config().ticks {
                index += 1;
                self.sim.reset(EvaluationSeed { trial_seed, index }).map_err(ctx("placing the robots"))?;
            }
            if let Some((id, req)) = self.reset.receive_request().map_err(ctx("reading a reset request"))? {
                let resp = match self.reset_to(&req) {
                    Ok(()) => wire::ResetResponse { success: true, message: String::new() },
                    Err(e) => wire::ResetResponse { success: false, message: e.to_string() },
                };
                self.reset.send_response(id, resp).map_err(ctx("answering reset"))?;
            }
            self.publish_state()?;
            self.publish_readings()?;
            next += period;
            let mut events = Events::with_capacity(64);
            loop {
                for (i, r) in self.robots.iter_mut().enumerate() {
                    while let Some((cmd, _)) = endpoint::take_valid(&r.motor_cmd, &mut r.dropped) {
                        self.commands[i] = MotorCommand { left: cmd.left, right: cmd.right };
                    }
                }
                let now = Instant::now();
                if now >= next {
                    break;
                }
                self.poll.poll(&mut events, Some(next - now)).map_err(ctx("waiting for commands"))?;
            }
            let commands = std::mem::take(&mut self.commands);
            self.sim.step(&commands);
            self.commands = commands;
            self.tick += 1;
        }
        Ok(())
    }

    fn run_evaluation(&mut self, req: &wire::EvaluateRequest) -> wire::EvaluateResponse {
        let fail = |message: String| wire::EvaluateResponse { success: false, message, ..Default::default() };
        let mine = &self.opts.fingerprint;
        if !req.fingerprint.is_empty() && !mine.is_empty() && req.fingerprint != *mine {
            return fail(format!(
                "the simulator runs another configuration (fingerprint {mine}) than the caller's ({}): start both with the same experiment, setting and flags",
                req.fingerprint
            ));
        }
        if let Err(e) = self.sim.reset(EvaluationSeed { trial_seed: req.trial_seed, index: req.evaluation_index }) {
            return fail(e.to_string());
        }
        let n = self.sim.robot_count();
        let mut missed = vec![0u32; n];
        let ticks = self.sim.config().ticks;
        for local in 0..ticks {
            let first = local == 0;
            match self.lockstep_tick(first, &mut missed) {
                Ok(()) => {}
                Err(e) => return fail(e.to_string()),
            }
        }
        self.report_dropped();
        let out = self.sim.outcome();
        let _ = self.diagnostics.publish(wire::Diagnostics { tick: self.tick, missed_ticks: missed.clone() });
        let m = out.metrics;
        wire::EvaluateResponse {
            success: true,
            message: String::new(),
            fitness: out.fitness,
            mean_light_distance_m: m.mean_light_distance_m,
            phototaxis_fraction: m.phototaxis_fraction,
            clusters: m.clusters as u32,
            largest_cluster_fraction: m.largest_cluster_fraction,
            missed_ticks: missed,
        }
    }

    fn publish_readings(&mut self) -> Result<()> {
        let tick = self.tick;
        let sensors = self.sim.sense();
        for (r, s) in self.robots.iter().zip(sensors) {
            r.light.publish(traffic::light_reading(tick, s)).map_err(ctx("publishing light"))?;
            r.neighbours.publish(traffic::neighbours(tick, s)).map_err(ctx("publishing neighbours"))?;
        }
        Ok(())
    }

    fn publish_state(&mut self) -> Result<()> {
        let state = traffic::tick_state(&self.sim, self.tick);
        self.clock.publish(state.clock).map_err(ctx("publishing /clock"))?;
        self.poses.publish(state.poses).map_err(ctx("publishing poses"))?;
        self.lights.publish(state.lights).map_err(ctx("publishing lights"))?;
        if let Some(markers) = state.markers {
            self.markers.publish(markers).map_err(ctx("publishing markers"))?;
        }
        Ok(())
    }

    /// One tick: publish, wait for every command (or the timeout), step.
    fn lockstep_tick(&mut self, first: bool, missed: &mut [u32]) -> Result<()> {
        self.publish_state()?;
        self.publish_readings()?;
        let n = self.robots.len();
        let mut got = vec![false; n];
        let mut remaining = n;
        let start = Instant::now();
        let mut last_send = start;
        let mut events = Events::with_capacity(n.max(8));
        loop {
            for (i, r) in self.robots.iter_mut().enumerate() {
                while let Some((cmd, _)) = endpoint::take_valid(&r.motor_cmd, &mut r.dropped) {
                    if cmd.tick == self.tick && !got[i] {
                        got[i] = true;
                        remaining -= 1;
                        self.commands[i] = MotorCommand { left: cmd.left, right: cmd.right };
                    }
                }
            }
            if remaining == 0 {
                break;
            }
            let now = Instant::now();
            if first {
                if now - start > self.opts.handshake_timeout {
                    let silent: Vec<usize> = (0..n).filter(|&i| !got[i]).collect();
                    return Err(RosError::Protocol(format!(
                        "handshake: robots {silent:?} never answered tick {} within {:?}; is a controller running for each?",
                        self.tick, self.opts.handshake_timeout
                    )));
                }
                if now - last_send > self.opts.handshake_resend {
                    self.publish_readings()?;
                    last_send = now;
                }
            } else if now - start > self.opts.tick_timeout {
                for i in (0..n).filter(|&i| !got[i]) {
                    missed[i] += 1;
                    self.commands[i] = MotorCommand::STOP;
                }
                break;
            }
            let wait = Duration::from_millis(if first { 20 } else { 50 });
            self.poll.poll(&mut events, Some(wait)).map_err(ctx("waiting for commands"))?;
        }
        let commands = std::mem::take(&mut self.commands);
        self.sim.step(&commands);
        self.commands = commands;
        self.tick += 1;
        Ok(())
    }

    /// Says on stderr which robots' command topics carried malformed samples since the last report.
    fn report_dropped(&mut self) {
        for (i, r) in self.robots.iter_mut().enumerate().filter(|(_, r)| r.dropped > r.reported) {
            eprintln!(
                "warning: dropped {} malformed samples on {} (a peer publishes another layout there)",
                r.dropped - r.reported,
                Topic::Robot(i, RobotTopic::MotorCmd).name()
            );
            r.reported = r.dropped;
        }
    }

    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }
}

/// A publisher of `topic` with its table QoS.
fn publisher<T: wire::WireType + ros2_client::Message>(node: &mut Node, topic: Topic) -> Result<Publisher<T>> {
    let dds = endpoint::topic(node, topic, &qos::of(topic.delivery()))?;
    node.create_publisher(&dds, None).map_err(ctx(&format!("{} publisher", topic.name())))
}
