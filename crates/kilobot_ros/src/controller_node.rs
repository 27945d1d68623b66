//! LUT controllers as ROS 2 nodes: one node per robot (namespace
//! `/kilobot_<i>`, with its `set_lut` service), all sharing one Context and
//! one polling loop, which measured far cheaper than a Context each (see
//! ROS2_NOTES.md).
//!
//! Two ways to talk to the simulator ([`Lockstep`]): the swarm fast path (one
//! `/kilobots/swarm_readings` message in, one `/kilobots/swarm_commands`
//! message out per tick for every hosted robot), or each robot's own
//! `light`, `neighbours` and `motor_cmd` topics, as a foreign controller
//! uses them. Both give the same commands for the same readings.
//!
//! A robot whose LUT has not been loaded does not answer: a controller that
//! restarted mid-run is silent (and the simulator says so) rather than
//! driving with a LUT the GA never gave it.

use crate::Result;
use crate::endpoint::{self, Drops};
use crate::introspect::NodeTools;
use crate::qos;
use crate::rmw::{Context, Node, Publisher, Server, Subscription, Waiter};
use crate::traffic;
use kilobot_controller::{Controller, Lut, LutController, MAX_MESSAGES, Sensors, SituationIndex};
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Delivery, Namespace, RobotTopic, Topic};
use rustdds::mio1::Token;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How a controller host exchanges readings and commands with the simulator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Lockstep {
    /// One message per tick for all hosted robots each way (fast).
    #[default]
    Swarm,
    /// Each robot's own light, neighbours and motor_cmd topics.
    PerRobot,
}

/// A robot's own topics, on the per-robot path.
struct RobotIo {
    light: Subscription<wire::LightReading>,
    neighbours: Subscription<wire::Neighbours>,
    motor_cmd: Publisher<wire::MotorCommand>,
    last_light: Option<(u64, f64)>,
    last_neighbours: Option<(u64, Vec<f64>)>,
}

struct HostedRobot {
    robot: usize,
    _node: Node,
    set_lut: Server<wire::SetLutRequest, wire::SetLutResponse>,
    /// None until the GA loads a LUT: the robot does not answer.
    controller: Option<LutController>,
    io: Option<RobotIo>,
}

/// The swarm path's two topics, on the host's own node
/// (`kilobot_controllers_<first robot>`), which also logs on /rosout.
struct SwarmIo {
    _node: Node,
    readings: Subscription<wire::SwarmReadings>,
    commands: Publisher<wire::SwarmCommands>,
    out: wire::SwarmCommands,
}

/// LUT controllers for a set of robots.
pub struct ControllerHost {
    /// Warnings: stderr, and /rosout on the swarm path's node.
    tools: NodeTools,
    robots: Vec<HostedRobot>,
    swarm: Option<SwarmIo>,
    index: SituationIndex,
    waiter: Waiter,
    drops: Drops,
    /// Answers that could not be sent (a full reliable window: a peer that
    /// died and is not yet forgotten); the simulator sees a silent robot.
    unsent: u64,
    unsent_reported: u64,
    last_sweep: Instant,
}

/// Tokens: swarm readings, then per robot k its set_lut (3k+1), light (3k+2), neighbours (3k+3).
const SWARM: Token = Token(0);

impl ControllerHost {
    /// Controllers for `robots` (indices) of the worker in namespace `ns`,
    /// picking their rows with `index`, on `lockstep`.
    pub fn new(
        context: impl Into<Context>,
        ns: &Namespace,
        robots: &[usize],
        index: SituationIndex,
        lockstep: Lockstep,
    ) -> Result<ControllerHost> {
        let context: Context = context.into();
        let lock = qos::of(Delivery::Lockstep);
        let mut waiter = Waiter::new(3 * robots.len() + 8)?;
        let mut out = Vec::with_capacity(robots.len());
        for (k, &i) in robots.iter().enumerate() {
            let robot_ns = ns.resolve(&topics::robot_namespace(i));
            let mut node = context.node(&robot_ns, "controller", false)?;
            let mut set_lut = node.server::<wire::SetLut>(&robot_ns, topics::SET_LUT, &lock)?;
            waiter.register(&mut set_lut, Token(3 * k + 1))?;
            let io = match lockstep {
                Lockstep::Swarm => None,
                Lockstep::PerRobot => {
                    let t = |r| Topic::Robot(i, r).name_in(ns);
                    let mut light = node.subscription(&t(RobotTopic::Light), &lock)?;
                    let mut neighbours = node.subscription(&t(RobotTopic::Neighbours), &lock)?;
                    let motor_cmd = node.publisher(&t(RobotTopic::MotorCmd), &lock)?;
                    waiter.register(&mut light, Token(3 * k + 2))?;
                    waiter.register(&mut neighbours, Token(3 * k + 3))?;
                    Some(RobotIo { light, neighbours, motor_cmd, last_light: None, last_neighbours: None })
                }
            };
            out.push(HostedRobot { robot: i, _node: node, set_lut, controller: None, io });
        }
        let (swarm, tools) = match lockstep {
            Lockstep::PerRobot => (None, NodeTools::stderr_only("kilobot_controller_node")),
            Lockstep::Swarm => {
                // One name per host: hosts never share a robot, so the lowest one names it.
                let name = format!("kilobot_controllers_{}", robots.first().copied().unwrap_or(0));
                let mut host = context.node(&endpoint::node_namespace(ns, "/"), &name, true)?;
                let mut readings = host.subscription(&Topic::SwarmReadings.name_in(ns), &lock)?;
                waiter.register(&mut readings, SWARM)?;
                let commands = host.publisher(&Topic::SwarmCommands.name_in(ns), &lock)?;
                let tools = NodeTools::rosout_only(&host, "kilobot_controller_node")?;
                (Some(SwarmIo { _node: host, readings, commands, out: wire::SwarmCommands::default() }), tools)
            }
        };
        Ok(ControllerHost {
            tools,
            robots: out,
            swarm,
            index,
            waiter,
            drops: Drops::default(),
            unsent: 0,
            unsent_reported: 0,
            last_sweep: Instant::now(),
        })
    }

    /// Answers readings and `set_lut` requests until `stop` is set.
    pub fn spin(&mut self, stop: &Arc<AtomicBool>) -> Result<()> {
        let mut woken = vec![false; self.robots.len()];
        while !stop.load(Ordering::Relaxed) {
            let tokens = self.waiter.wait(Duration::from_millis(5))?;
            // Serve what woke us; every 50 ms (or on a quiet wake) everything,
            // in case a wake-up was coalesced away.
            let sweep = tokens.is_empty() || self.last_sweep.elapsed() > Duration::from_millis(50);
            let mut swarm = sweep;
            woken.iter_mut().for_each(|w| *w = false);
            for &token in tokens {
                match token {
                    SWARM => swarm = true,
                    Token(t) => {
                        if let Some(w) = woken.get_mut((t - 1) / 3) {
                            *w = true;
                        }
                    }
                }
            }
            if sweep {
                self.last_sweep = Instant::now();
                woken.iter_mut().for_each(|w| *w = true);
            }
            self.serve(&woken, swarm);
            self.warn_now_and_then();
        }
        Ok(())
    }

    fn serve(&mut self, robots: &[bool], swarm: bool) {
        for (r, _) in self.robots.iter_mut().zip(robots).filter(|(_, w)| **w) {
            r.serve_set_lut(self.index, &mut self.drops);
            r.answer_own_topics(&mut self.drops, &mut self.unsent);
        }
        if swarm {
            self.answer_swarm();
        }
    }

    /// Answers every swarm readings message that has arrived (also a
    /// repeated tick: the simulator re-sends the first tick of an
    /// evaluation until everyone has answered).
    fn answer_swarm(&mut self) {
        let Some(io) = &mut self.swarm else { return };
        while let Some((m, _)) = self.drops.take(&io.readings, Topic::SwarmReadings) {
            let sensors = match traffic::readings_of(&m) {
                Ok(s) => s,
                Err(_) => {
                    self.drops.count(Topic::SwarmReadings, "inconsistent arrays");
                    continue;
                }
            };
            io.out.tick = m.tick;
            io.out.robots.clear();
            io.out.left.clear();
            io.out.right.clear();
            for r in &mut self.robots {
                let (Some(c), Some(s)) = (&mut r.controller, sensors.get(r.robot)) else { continue };
                let cmd = c.step(s);
                io.out.robots.push(r.robot as u32);
                io.out.left.push(cmd.left);
                io.out.right.push(cmd.right);
            }
            if !io.out.robots.is_empty() && io.commands.publish(io.out.clone()).is_err() {
                self.unsent += 1;
            }
        }
    }

    fn warn_now_and_then(&mut self) {
        self.drops.warn_now_and_then(&self.tools);
        // At the first, then at each doubling: a dead peer is not forgotten for up to a minute.
        if self.unsent > self.unsent_reported && self.unsent >= 2 * self.unsent_reported {
            self.tools.warn(&format!(
                "{} answers could not be sent so far (a peer stopped acknowledging; DDS forgets a dead one within a minute)",
                self.unsent
            ));
            self.unsent_reported = self.unsent;
        }
    }
}

impl HostedRobot {
    fn serve_set_lut(&mut self, index: SituationIndex, drops: &mut Drops) {
        let what = Topic::Robot(self.robot, RobotTopic::MotorCmd);
        loop {
            let (id, req) = match self.set_lut.receive_request() {
                Ok(Some(request)) => request,
                Ok(None) => return,
                // A request that does not decode carries no id to answer.
                Err(_) => {
                    drops.count(what, "malformed set_lut request");
                    continue;
                }
            };
            let resp = match Lut::from_genes(&req.genes) {
                Ok(lut) => {
                    self.controller = Some(LutController::new(lut, index));
                    wire::SetLutResponse { success: true, message: String::new() }
                }
                Err(e) => wire::SetLutResponse { success: false, message: e.to_string() },
            };
            // An answer that cannot go out is repeated by the client.
            let _ = self.set_lut.send_response(id, resp);
        }
    }

    /// On the per-robot path: answers every time a (light, neighbours)
    /// pair of one tick is complete.
    fn answer_own_topics(&mut self, drops: &mut Drops, unsent: &mut u64) {
        let Some(io) = &mut self.io else { return };
        let (light_topic, neighbours_topic) =
            (Topic::Robot(self.robot, RobotTopic::Light), Topic::Robot(self.robot, RobotTopic::Neighbours));
        loop {
            let mut progressed = false;
            if let Some((m, _)) = drops.take(&io.light, light_topic) {
                io.last_light = Some((m.tick, m.light));
                progressed = true;
                answer_if_paired(io, &mut self.controller, unsent);
            }
            if let Some((m, _)) = drops.take(&io.neighbours, neighbours_topic) {
                io.last_neighbours = Some((m.tick, m.distances_mm));
                progressed = true;
                answer_if_paired(io, &mut self.controller, unsent);
            }
            if !progressed {
                break;
            }
        }
    }
}

fn answer_if_paired(io: &mut RobotIo, controller: &mut Option<LutController>, unsent: &mut u64) {
    let (Some((tl, light)), Some((tn, distances))) = (&io.last_light, &io.last_neighbours) else {
        return;
    };
    if tl != tn {
        return;
    }
    if let Some(c) = controller {
        // A Kilobot hears at most MAX_MESSAGES; a peer that sends more is
        // cut to the first ones rather than crashing the controller.
        let heard = &distances[..distances.len().min(MAX_MESSAGES)];
        let cmd = c.step(&Sensors::new(*light, heard));
        if io.motor_cmd.publish(traffic::motor_command(*tl, &cmd)).is_err() {
            *unsent += 1;
        }
    }
    // Consume the pair, so that only a fresh reading triggers the next answer.
    io.last_light = None;
    io.last_neighbours = None;
}
