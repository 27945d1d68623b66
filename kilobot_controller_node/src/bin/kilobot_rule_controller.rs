//! An alternative controller that is not a LUT: a hand-written rule, as an
//! example of driving robots of the graph with your own node (CONTROLLERS.md).
//!
//!     kilobots evolve exp1a --setting N --transport ros2 --external-robots 3,7 &
//!     kilobot_rule_controller --robots 3,7
//!
//! The rule: bright and someone close: stop; bright: creep in a tight turn;
//! dark: drive in a wide arc. It speaks only the topics of the contract, with
//! the wire types of `kilobot_msgs` and plain ros2-client.

use clap::Parser;
use kilobot_msgs::{LightReading, MotorCommand, Neighbours};
use ros2_client::dds::{Context, Publisher, Subscription};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(name = "kilobot_rule_controller", version)]
struct Args {
    /// Robots to drive, e.g. 3,7 or 0-4.
    #[arg(long)]
    robots: String,
    /// Robots in the swarm (to check the list).
    #[arg(long, default_value_t = 50)]
    robot_count: usize,
}

/// The contract's QoS: reliable, volatile, KeepLast(16).
fn qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 16 })
}

fn rule(light: f64, distances: &[f64]) -> (f64, f64) {
    let close = distances.iter().any(|&d| d < 50.0);
    match (light > 0.7, close) {
        (true, true) => (0.0, 0.0),
        (true, false) => (0.3, 0.1),
        (false, _) => (1.0, 0.9),
    }
}

struct Robot {
    light: Subscription<LightReading>,
    neighbours: Subscription<Neighbours>,
    cmd: Publisher<MotorCommand>,
    last_light: Option<LightReading>,
    last_neighbours: Option<Neighbours>,
}

fn main() -> ExitCode {
    let args = Args::parse_from(kilobot_ros::args::strip_ros_args(std::env::args()));
    let robots = match kilobot_ros::args::parse_robots(&args.robots, args.robot_count) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: --robots: {e}");
            return ExitCode::from(2);
        }
    };
    let run = || -> Result<(), Box<dyn std::error::Error>> {
        // Secured as any ROS 2 node is: ROS_SECURITY_ENABLE=true, ROS_SECURITY_KEYSTORE
        // and an enclave (`--ros-args --enclave NAME`, ROS_SECURITY_ENCLAVE_OVERRIDE,
        // default /kilobots/controllers) that may drive these robots.
        let enclave_arg = kilobot_ros::args::ros_args_enclave(std::env::args());
        let security = kilobot_ros::security::Security::from_env(None, enclave_arg.as_deref())?;
        let enclave = security.enclave(kilobot_ros::security::permissions::CONTROLLERS_ENCLAVE)?;
        let ctx: Context =
            kilobot_ros::net::secure_context(kilobot_ros::net::Reach::from_env(false), enclave.as_ref())?;
        let mut node = ctx.new_node(NodeName::new("/", "rule_controller")?, NodeOptions::new().enable_rosout(false))?;
        let mut all = Vec::new();
        for i in robots {
            let ns = format!("/kilobot_{i}");
            let topic = |node: &mut ros2_client::dds::Node, name: &str, ros_type: &str| {
                let (pkg, ty) = kilobot_msgs::package_and_name(ros_type).expect("our types are pkg/msg/Type");
                node.create_topic(&Name::new(&ns, name).expect("valid name"), MessageTypeName::new(pkg, ty), &qos())
            };
            let t = topic(&mut node, "light", LightReading::ROS_TYPE)?;
            let light = node.create_subscription(&t, None)?;
            let t = topic(&mut node, "neighbours", Neighbours::ROS_TYPE)?;
            let neighbours = node.create_subscription(&t, None)?;
            let t = topic(&mut node, "motor_cmd", MotorCommand::ROS_TYPE)?;
            let cmd = node.create_publisher(&t, None)?;
            all.push(Robot { light, neighbours, cmd, last_light: None, last_neighbours: None });
        }
        eprintln!("kilobot_rule_controller: driving {} robots", all.len());
        loop {
            let mut idle = true;
            for r in &mut all {
                while let Some((m, _)) = r.light.take()? {
                    r.last_light = Some(m);
                    idle = false;
                    answer(r)?;
                }
                while let Some((m, _)) = r.neighbours.take()? {
                    r.last_neighbours = Some(m);
                    idle = false;
                    answer(r)?;
                }
            }
            if idle {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Answers once both readings of one tick are in.
fn answer(r: &mut Robot) -> Result<(), Box<dyn std::error::Error>> {
    if let (Some(l), Some(n)) = (&r.last_light, &r.last_neighbours)
        && l.tick == n.tick
    {
        let (left, right) = rule(l.light, &n.distances_mm);
        r.cmd.publish(MotorCommand { tick: l.tick, left, right })?;
        r.last_light = None;
        r.last_neighbours = None;
    }
    Ok(())
}
