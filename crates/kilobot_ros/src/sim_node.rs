//! The simulator node: the pure `Simulation` behind topics and services,
//! stepping in lockstep with the controllers.

use crate::endpoint::{self, DropMark, Drops};
use crate::introspect::{self, NodeTools, Param};
use crate::qos;
use crate::traffic;
use crate::{Result, RosError, ctx};
use kilobot_controller::MotorCommand;
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Namespace, RobotTopic, Topic};
use kilobot_sim::{EvaluationSeed, Simulation};
use ros2_client::{Context, Gid, Node, Publisher, Server, Subscription};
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
    /// After this long without a robot's command for the current tick the
    /// evaluation ends, naming the silent robots (2 s).
    pub tick_timeout: Duration,
    /// At the first tick of an evaluation the readings are re-sent every
    /// `handshake_resend` until every robot has answered (100 ms) ...
    pub handshake_resend: Duration,
    /// ... for at most this long, then the evaluation fails (30 s).
    pub handshake_timeout: Duration,
    /// A digest of the simulation config this node runs; an evaluate
    /// request that names another is refused (empty: no check).
    pub fingerprint: String,
    /// Where its topics and services live (bare names by default); it
    /// announces itself with it on /kilobots/workers.
    pub namespace: Namespace,
    /// Settings the node cannot know itself (the experiment's name, the
    /// setting), shown to `ros2 param` beside its own (`sim.*`, `node.*`).
    pub parameters: Vec<Param>,
}

impl SimNodeOptions {
    /// The options of a simulator of `cfg`'s `setting` in namespace `ns`:
    /// its fingerprint, and the experiment and setting as parameters.
    pub fn for_setting(
        cfg: &kilobot_evolve::ExperimentConfig,
        setting: &kilobot_evolve::Setting,
        ns: Namespace,
    ) -> SimNodeOptions {
        SimNodeOptions {
            fingerprint: cfg.fingerprint(setting),
            namespace: ns,
            parameters: vec![
                Param::string("experiment", &cfg.name, "the experiment (preset or config file name)"),
                Param::string("setting", setting.to_string(), "the setting whose situation index scores the fitness"),
                Param::integer("seed", cfg.seed as i64, "the experiment's master seed"),
            ],
            ..SimNodeOptions::default()
        }
    }
}

impl Default for SimNodeOptions {
    fn default() -> Self {
        SimNodeOptions {
            tick_timeout: Duration::from_secs(2),
            handshake_resend: Duration::from_millis(100),
            handshake_timeout: Duration::from_secs(30),
            fingerprint: String::new(),
            namespace: Namespace::default(),
            parameters: Vec::new(),
        }
    }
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

/// Why an evaluation ended early.
#[derive(Debug)]
enum Abort {
    /// These robots sent no command for tick `since` within the tick timeout
    /// (or, at the first tick, within the handshake timeout).
    Silent { robots: Vec<usize>, since: u64, waited: Duration },
    /// Two writers drive one robot.
    TwoDrivers { robot: usize, first: Gid, second: Gid },
    /// DDS failed.
    Dds(RosError),
}

impl std::fmt::Display for Abort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Abort::Silent { robots, since, waited } => write!(
                f,
                "controller for robots {} silent since tick {since} (no command within {waited:?})",
                crate::args::robot_ranges(robots)
            ),
            Abort::TwoDrivers { robot, first, second } => write!(
                f,
                "robot {robot} has two command publishers ({first:?} and {second:?}): only one controller may drive a robot; stop the other (or leave the robot out with --external-robots)"
            ),
            Abort::Dds(e) => write!(f, "{e}"),
        }
    }
}

impl From<RosError> for Abort {
    fn from(e: RosError) -> Abort {
        Abort::Dds(e)
    }
}

/// What `ros2 param list /kilobot_sim` shows: the simulation config as the
/// config file spells it (`sim.arena.size_m`, ...), the node's own options
/// (`node.*`) and what its caller adds (the experiment, the setting).
fn parameters(sim: &Simulation, opts: &SimNodeOptions) -> Vec<Param> {
    let mut p = opts.parameters.clone();
    p.extend(introspect::flatten("sim", sim.config(), "the simulation config (MODEL.md), as the config file spells it"));
    p.push(Param::string(
        "node.fingerprint",
        &opts.fingerprint,
        "digest of the config; evaluate requests naming another are refused",
    ));
    p.push(Param::string(
        "node.namespace",
        endpoint::node_namespace(&opts.namespace, "/"),
        "worker namespace of every topic and service (/ for bare names)",
    ));
    p.push(Param::integer(
        "node.tick_timeout_ms",
        opts.tick_timeout.as_millis() as i64,
        "how long a robot may stay silent within an evaluation",
    ));
    p.push(Param::integer(
        "node.handshake_timeout_ms",
        opts.handshake_timeout.as_millis() as i64,
        "how long the first tick waits for every robot",
    ));
    p.push(Param::integer("node.robots", sim.robot_count() as i64, "robots in the swarm"));
    p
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
    poll: Poll,
    events: Events,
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
}

impl SimNode {
    pub fn new(context: &Context, sim: Simulation, opts: SimNodeOptions) -> Result<SimNode> {
        let ns = opts.namespace.clone();
        let mut node = endpoint::node_seen_by_tools(context, &endpoint::node_namespace(&ns, "/"), "kilobot_sim")?;
        let tools = NodeTools::new(&mut node, "kilobot_sim", parameters(&sim, &opts))?;
        let poll = Poll::new().map_err(ctx("mio poll"))?;
        let n = sim.robot_count();
        let mut robots = Vec::with_capacity(n);
        for i in 0..n {
            let t = |r| Topic::Robot(i, r);
            let light = publisher(&mut node, &ns, t(RobotTopic::Light))?;
            let neighbours = publisher(&mut node, &ns, t(RobotTopic::Neighbours))?;
            let mut motor_cmd = subscription(&mut node, &ns, t(RobotTopic::MotorCmd))?;
            poll.registry()
                .register(&mut motor_cmd, Token(i), Interest::READABLE)
                .map_err(ctx("registering a subscription"))?;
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
        poll.registry()
            .register(&mut swarm_commands, swarm_token(n), Interest::READABLE)
            .map_err(ctx("registering a subscription"))?;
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
        let reset = endpoint::server::<wire::Reset>(&mut node, &services, topics::RESET, &lock)?;
        let evaluate = endpoint::server::<wire::Evaluate>(&mut node, &services, topics::EVALUATE, &lock)?;
        arena.publish(traffic::arena(sim.config().arena.size_m)).map_err(ctx("publishing the arena"))?;
        Ok(SimNode {
            context: context.clone(),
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
            poll,
            events: Events::with_capacity(n + 64),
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
            if let Some((id, req)) = self.take_request_reset() {
                self.serve_reset(id, &req);
            }
            self.refresh_listeners(true);
            self.publish_state();
            self.publish_readings();
            next += period;
            loop {
                // In free-running mode a command of any tick counts, and any writer may drive.
                let _ = self.take_commands(None, &mut |s, i, (_, c, _)| {
                    s.commands[i] = c;
                    Ok(())
                });
                let now = Instant::now();
                if now >= next {
                    break;
                }
                crate::endpoint::poll_retrying(&mut self.poll, &mut self.events, next - now)
                    .map_err(ctx("waiting for commands"))?;
            }
            let commands = std::mem::take(&mut self.commands);
            self.sim.step(&commands);
            self.commands = commands;
            self.tick += 1;
            self.drops.warn_now_and_then(&self.tools);
        }
        Ok(())
    }

    fn run_evaluation(&mut self, req: &wire::EvaluateRequest) -> wire::EvaluateResponse {
        self.evaluation_drops = self.drops.mark();
        let mine = &self.opts.fingerprint;
        if !req.fingerprint.is_empty() && !mine.is_empty() && req.fingerprint != *mine {
            let message = format!(
                "the simulator runs another configuration (fingerprint {mine}) than the caller's ({}): start both with the same experiment, setting and flags",
                req.fingerprint
            );
            return self.answer(false, message);
        }
        if let Err(e) = self.sim.reset(EvaluationSeed { trial_seed: req.trial_seed, index: req.evaluation_index }) {
            return self.answer(false, e.to_string());
        }
        // Commands that came before this evaluation belong to none.
        let _ = self.take_commands(None, &mut |_, _, _| Ok(()));
        self.robots.iter_mut().for_each(|r| r.driver = None);
        self.refresh_listeners(true);
        let ticks = self.sim.config().ticks;
        for local in 0..ticks {
            if let Err(abort) = self.lockstep_tick(local == 0) {
                let mut resp = self.answer(false, abort.to_string());
                if let Abort::Silent { robots, since, .. } = abort {
                    resp.silent_robots = robots.iter().map(|&i| i as u32).collect();
                    resp.silent_since_tick = since;
                }
                return resp;
            }
        }
        let out = self.sim.outcome();
        let m = out.metrics;
        wire::EvaluateResponse {
            fitness: out.fitness,
            mean_light_distance_m: m.mean_light_distance_m,
            phototaxis_fraction: m.phototaxis_fraction,
            clusters: m.clusters as u32,
            largest_cluster_fraction: m.largest_cluster_fraction,
            ..self.answer(true, String::new())
        }
    }

    /// The drop counts so far, with what DDS Security refused.
    fn diagnostics(&self) -> wire::Diagnostics {
        let mut counts = self.drops.counts();
        counts.extend(security_rows(rustdds::security_rejections()));
        wire::Diagnostics {
            tick: self.tick,
            dropped_topics: counts.iter().map(|c| c.0.clone()).collect(),
            dropped_reasons: counts.iter().map(|c| c.1.clone()).collect(),
            dropped_counts: counts.iter().map(|c| c.2).collect(),
        }
    }

    /// The diagnostics on the heartbeat topic, if a second has passed since
    /// the last (or `now`: an evaluation begins).
    fn heartbeat(&mut self, now: bool) {
        if now || self.heartbeat_at.elapsed() >= Duration::from_secs(1) {
            self.heartbeat_at = Instant::now();
            let _ = self.heartbeat.publish(self.diagnostics());
            self.announce(true);
        }
    }

    /// Says (stderr and /rosout) what DDS Security refused since the last report, if anything.
    fn warn_of_security_rejections(&mut self) {
        let now = rustdds::security_rejections();
        if now != self.security_reported {
            self.security_reported = now;
            let rows: Vec<String> = security_rows(now).iter().map(|(_, what, n)| format!("{what}: {n}")).collect();
            self.tools.warn(&format!(
                "DDS Security so far: {} (unauthenticated, unprotected or forged traffic, in this process)",
                rows.join(", ")
            ));
        }
    }

    /// Tells GAs on /kilobots/workers where this worker is and what it runs.
    fn announce(&mut self, busy: bool) {
        self.announced_at = Instant::now();
        let _ = self.workers.publish(wire::Worker {
            namespace: self.opts.namespace.as_str().to_string(),
            fingerprint: self.opts.fingerprint.clone(),
            robots: self.robots.len() as u32,
            evaluations: self.evaluations,
            busy,
        });
    }

    /// An answer carrying the drop counts, also sent on /kilobots/diagnostics.
    fn answer(&mut self, success: bool, message: String) -> wire::EvaluateResponse {
        self.drops.warn(&self.tools);
        self.warn_of_security_rejections();
        if !success {
            self.tools.warn(&format!("evaluation failed: {message}"));
        }
        let _ = self.diagnostics.publish(self.diagnostics());
        // The answer counts this evaluation's drops; /kilobots/diagnostics all since start.
        let counts = self.drops.counts_since(&self.evaluation_drops);
        wire::EvaluateResponse {
            success,
            message,
            dropped_topics: counts.iter().map(|c| c.0.clone()).collect(),
            dropped_reasons: counts.iter().map(|c| c.1.clone()).collect(),
            dropped_counts: counts.iter().map(|c| c.2).collect(),
            ..Default::default()
        }
    }

    /// Finds out from discovery who reads what, at most once a second unless `now`.
    fn refresh_listeners(&mut self, now: bool) {
        if !now && self.listeners_at.elapsed() < Duration::from_secs(1) {
            return;
        }
        self.listeners_at = Instant::now();
        let read = crate::endpoint::read_topics(&self.context);
        let ns = &self.opts.namespace;
        let wanted = |t: Topic| read.contains(&format!("rt{}", t.name_in(ns)));
        self.listeners = Listeners {
            clock: wanted(Topic::Clock),
            poses: wanted(Topic::Poses),
            markers: wanted(Topic::Markers),
            lights: wanted(Topic::Lights),
            swarm: wanted(Topic::SwarmReadings),
        };
        for (i, r) in self.robots.iter_mut().enumerate() {
            r.wants_light = wanted(Topic::Robot(i, RobotTopic::Light));
            r.wants_neighbours = wanted(Topic::Robot(i, RobotTopic::Neighbours));
        }
    }

    /// Publishes this tick's readings: in one swarm message, and on each
    /// robot's own topics where someone reads them. A reading that cannot
    /// go out (a full reliable window) leaves its robot silent for now: the
    /// handshake re-sends, and a robot silent for a whole tick timeout ends
    /// the evaluation.
    fn publish_readings(&mut self) {
        let tick = self.tick;
        let sensors = self.sim.sense();
        if self.listeners.swarm {
            traffic::swarm_readings(tick, sensors, &mut self.readings);
            let _ = self.swarm_readings.publish(self.readings.clone());
        }
        for (r, s) in self.robots.iter().zip(sensors) {
            if r.wants_light {
                let _ = r.light.publish(traffic::light_reading(tick, s));
            }
            if r.wants_neighbours {
                let _ = r.neighbours.publish(traffic::neighbours(tick, s));
            }
        }
    }

    /// Publishes the world's state where someone reads it; a viewer that
    /// cannot keep up loses frames, never the lockstep.
    fn publish_state(&mut self) {
        let l = &self.listeners;
        if !(l.clock || l.poses || l.lights || l.markers) {
            return;
        }
        let state = traffic::tick_state(&self.sim, self.tick);
        if l.clock {
            let _ = self.clock.publish(state.clock);
        }
        if l.poses {
            let _ = self.poses.publish(state.poses);
        }
        if l.lights {
            let _ = self.lights.publish(state.lights);
        }
        if let Some(markers) = state.markers.filter(|_| l.markers) {
            let _ = self.markers.publish(markers);
        }
    }

    /// Takes the commands that have arrived (of robot `only`, or all) and
    /// hands each valid one to `accept(robot, command, writer)`.
    fn take_commands(
        &mut self,
        woken: Option<&[bool]>,
        accept: &mut dyn FnMut(&mut SimNode, usize, (u64, MotorCommand, Gid)) -> std::result::Result<(), Abort>,
    ) -> std::result::Result<(), Abort> {
        let n = self.robots.len();
        if woken.is_none_or(|w| w[n]) {
            while let Some((m, info)) = self.drops.take(&self.swarm_commands, Topic::SwarmCommands) {
                match traffic::commands_of(&m, n) {
                    Ok(list) => {
                        for (i, c) in list {
                            accept(self, i, (m.tick, c, info.publisher_gid()))?;
                        }
                    }
                    Err(traffic::SwarmLayoutError::Lengths) => {
                        self.drops.count(Topic::SwarmCommands, "inconsistent arrays")
                    }
                    Err(traffic::SwarmLayoutError::UnknownRobot(_)) => {
                        self.drops.count(Topic::SwarmCommands, "a robot that does not exist")
                    }
                    Err(traffic::SwarmLayoutError::Repeated(_)) => {
                        self.drops.count(Topic::SwarmCommands, "a robot twice")
                    }
                }
            }
        }
        for i in 0..n {
            if woken.is_some_and(|w| !w[i]) {
                continue;
            }
            let topic = Topic::Robot(i, RobotTopic::MotorCmd);
            while let Some((m, info)) = self.drops.take(&self.robots[i].motor_cmd, topic) {
                accept(self, i, (m.tick, MotorCommand { left: m.left, right: m.right }, info.publisher_gid()))?;
            }
        }
        Ok(())
    }

    /// One command for robot `i` in lockstep: counts if it is for this tick
    /// and from the robot's one driver.
    fn accept(&mut self, i: usize, (tick, c, writer): (u64, MotorCommand, Gid)) -> std::result::Result<(), Abort> {
        match self.robots[i].driver {
            None => self.robots[i].driver = Some(writer),
            Some(first) if first != writer => return Err(Abort::TwoDrivers { robot: i, first, second: writer }),
            Some(_) => {}
        }
        if tick != self.tick || self.got[i] {
            return Ok(());
        }
        let in_range = |v: f64| (0.0..=1.0).contains(&v);
        if !(in_range(c.left) && in_range(c.right)) {
            // Applied as the embedded run would (clamped, NaN as 0), and counted.
            self.drops.count(Topic::Robot(i, RobotTopic::MotorCmd), "out-of-range command (clamped)");
        }
        self.got[i] = true;
        self.commands[i] = c;
        Ok(())
    }

    /// One tick: publish, wait for every command, step. A robot silent for
    /// the tick timeout (the handshake timeout at the first tick) ends the
    /// evaluation: no tick is ever stepped with a command missing.
    fn lockstep_tick(&mut self, first: bool) -> std::result::Result<(), Abort> {
        self.refresh_listeners(false);
        self.heartbeat(first);
        self.publish_state();
        self.publish_readings();
        let n = self.robots.len();
        self.got.iter_mut().for_each(|g| *g = false);
        let start = Instant::now();
        let mut last_send = start;
        // Reused across ticks (an aborted tick leaves it taken: it is rebuilt).
        let mut woken = std::mem::take(&mut self.woken);
        woken.clear();
        woken.resize(n + 1, true);
        let limit = if first { self.opts.handshake_timeout } else { self.opts.tick_timeout };
        loop {
            let mut accept = |s: &mut SimNode, i, c| s.accept(i, c);
            self.take_commands(Some(&woken), &mut accept)?;
            if self.got.iter().all(|&g| g) {
                break;
            }
            let now = Instant::now();
            if now - start > limit {
                let robots: Vec<usize> = (0..n).filter(|&i| !self.got[i]).collect();
                return Err(Abort::Silent { robots, since: self.tick, waited: limit });
            }
            self.heartbeat(false);
            if first && now - last_send > self.opts.handshake_resend {
                self.refresh_listeners(true);
                self.publish_state();
                self.publish_readings();
                last_send = now;
            }
            let wait = Duration::from_millis(if first { 20 } else { 50 });
            crate::endpoint::poll_retrying(&mut self.poll, &mut self.events, wait)
                .map_err(ctx("waiting for commands"))?;
            woken.iter_mut().for_each(|w| *w = false);
            if self.events.is_empty() {
                woken.iter_mut().for_each(|w| *w = true);
            }
            for e in self.events.iter() {
                if let Some(w) = woken.get_mut(e.token().0) {
                    *w = true;
                }
            }
        }
        self.woken = woken;
        let commands = std::mem::take(&mut self.commands);
        self.sim.step(&commands);
        self.commands = commands;
        self.tick += 1;
        Ok(())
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
    let dds = endpoint::topic_in(node, ns, topic, &qos::of(topic.delivery()))?;
    node.create_subscription(&dds, None).map_err(ctx(&format!("{} subscription", topic.name_in(ns))))
}

/// A publisher of `topic` in namespace `ns` with its table QoS.
fn publisher<T: wire::WireType + ros2_client::Message>(
    node: &mut Node,
    ns: &Namespace,
    topic: Topic,
) -> Result<Publisher<T>> {
    let dds = endpoint::topic_in(node, ns, topic, &qos::of(topic.delivery()))?;
    node.create_publisher(&dds, None).map_err(ctx(&format!("{} publisher", topic.name_in(ns))))
}

/// What DDS Security refused, as rows of the diagnostics: (`(DDS Security)`,
/// what, count), none zero. The counts are rustdds's, over all participants
/// of the process (`evolve --transport ros2` runs every node in one).
fn security_rows(r: rustdds::SecurityRejections) -> Vec<(String, String, u64)> {
    [(r.participants, "participants refused"), (r.submessages, "submessages rejected")]
        .into_iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| ("(DDS Security)".to_string(), what.to_string(), n))
        .collect()
}
