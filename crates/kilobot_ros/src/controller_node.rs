//! LUT controllers as ROS 2 nodes: one node per robot (namespace
//! `/kilobot_<i>`), all sharing one Context and one polling loop, which
//! measured far cheaper than a Context each (see ROS2_NOTES.md).

use crate::endpoint;
use crate::qos;
use crate::{Result, ctx};
use kilobot_controller::{Controller, GENOME_LEN, Lut, LutController, MAX_MESSAGES, Sensors, SituationIndex};
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Delivery, RobotTopic, Topic};
use ros2_client::{Context, Node, Publisher, Server, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

struct RobotController {
    /// The node's name, for warnings (`/kilobot_3/controller`).
    name: String,
    _node: Node,
    light: Subscription<wire::LightReading>,
    neighbours: Subscription<wire::Neighbours>,
    motor_cmd: Publisher<wire::MotorCommand>,
    set_lut: Server<wire::SetLutRequest, wire::SetLutResponse>,
    controller: LutController,
    last_light: Option<(u64, f64)>,
    last_neighbours: Option<(u64, Vec<f64>)>,
    /// Malformed samples and requests dropped, and how many were reported.
    dropped: u64,
    reported: u64,
}

/// LUT controllers for a set of robots. Until `set_lut` is called a robot's
/// LUT is all zeros: it answers every tick, standing still.
pub struct ControllerHost {
    robots: Vec<RobotController>,
    poll: Poll,
}

impl ControllerHost {
    /// Controllers for `robots` (indices), picking their rows with `index`.
    pub fn new(context: &Context, robots: &[usize], index: SituationIndex) -> Result<ControllerHost> {
        let lock = qos::of(Delivery::Lockstep);
        let poll = Poll::new().map_err(ctx("mio poll"))?;
        let mut out = Vec::with_capacity(robots.len());
        for (k, &i) in robots.iter().enumerate() {
            let ns = topics::robot_namespace(i);
            let mut node = endpoint::node(context, &ns, "controller")?;
            let t = endpoint::topic(&mut node, Topic::Robot(i, RobotTopic::Light), &lock)?;
            let mut light = node.create_subscription(&t, None).map_err(ctx("light subscription"))?;
            let t = endpoint::topic(&mut node, Topic::Robot(i, RobotTopic::Neighbours), &lock)?;
            let mut neighbours = node.create_subscription(&t, None).map_err(ctx("neighbours subscription"))?;
            let t = endpoint::topic(&mut node, Topic::Robot(i, RobotTopic::MotorCmd), &lock)?;
            let motor_cmd = node.create_publisher(&t, None).map_err(ctx("motor_cmd publisher"))?;
            let set_lut = endpoint::server::<wire::SetLut>(&mut node, &ns, topics::SET_LUT, &lock)?;
            poll.registry().register(&mut light, Token(2 * k), Interest::READABLE).map_err(ctx("registering"))?;
            poll.registry()
                .register(&mut neighbours, Token(2 * k + 1), Interest::READABLE)
                .map_err(ctx("registering"))?;
            let zeros = Lut::from_genes(&[0.0; GENOME_LEN]).expect("zeros are a valid LUT");
            out.push(RobotController {
                name: format!("{ns}/controller"),
                _node: node,
                light,
                neighbours,
                motor_cmd,
                set_lut,
                controller: LutController::new(zeros, index),
                last_light: None,
                last_neighbours: None,
                dropped: 0,
                reported: 0,
            });
        }
        Ok(ControllerHost { robots: out, poll })
    }

    /// Answers readings and `set_lut` requests until `stop` is set.
    pub fn spin(&mut self, stop: &Arc<AtomicBool>) -> Result<()> {
        let mut events = Events::with_capacity(64);
        while !stop.load(Ordering::Relaxed) {
            self.poll.poll(&mut events, Some(Duration::from_millis(5))).map_err(ctx("waiting for readings"))?;
            self.serve_once()?;
        }
        Ok(())
    }

    /// Handles whatever has arrived, without blocking.
    pub fn serve_once(&mut self) -> Result<()> {
        for r in &mut self.robots {
            while let Some((req, id)) = match r.set_lut.receive_request() {
                Ok(request) => request.map(|(id, req)| (req, id)),
                Err(_) => {
                    // A request that does not decode carries no id to answer.
                    r.dropped += 1;
                    None
                }
            } {
                let resp = match Lut::from_genes(&req.genes) {
                    Ok(lut) => {
                        r.controller.lut = lut;
                        wire::SetLutResponse { success: true, message: String::new() }
                    }
                    Err(e) => wire::SetLutResponse { success: false, message: e.to_string() },
                };
                r.set_lut.send_response(id, resp).map_err(ctx("answering set_lut"))?;
            }
            // Answer every time a (light, neighbours) pair of one tick is
            // complete, also for a repeated tick: the simulator re-sends the
            // first tick of an evaluation until everyone has answered.
            loop {
                let mut progressed = false;
                if let Some((m, _)) = endpoint::take_valid(&r.light, &mut r.dropped) {
                    r.last_light = Some((m.tick, m.light));
                    progressed = true;
                    r.answer_if_paired()?;
                }
                if let Some((m, _)) = endpoint::take_valid(&r.neighbours, &mut r.dropped) {
                    r.last_neighbours = Some((m.tick, m.distances_mm));
                    progressed = true;
                    r.answer_if_paired()?;
                }
                if !progressed {
                    break;
                }
            }
            if r.dropped > r.reported && (r.reported == 0 || r.dropped - r.reported >= 1000) {
                eprintln!("warning: {}: dropped {} malformed samples or requests", r.name, r.dropped - r.reported);
                r.reported = r.dropped;
            }
        }
        Ok(())
    }
}

impl RobotController {
    fn answer_if_paired(&mut self) -> Result<()> {
        let (Some((tl, light)), Some((tn, distances))) = (&self.last_light, &self.last_neighbours) else {
            return Ok(());
        };
        if tl != tn {
            return Ok(());
        }
        // A Kilobot hears at most MAX_MESSAGES; a peer that sends more is
        // cut to the first ones rather than crashing the controller.
        let heard = &distances[..distances.len().min(MAX_MESSAGES)];
        let cmd = self.controller.step(&Sensors::new(*light, heard));
        let tick = *tl;
        self.motor_cmd
            .publish(wire::MotorCommand { tick, left: cmd.left, right: cmd.right })
            .map_err(ctx("publishing motor_cmd"))?;
        // Consume the pair, so that only a fresh reading triggers the next answer.
        self.last_light = None;
        self.last_neighbours = None;
        Ok(())
    }
}
