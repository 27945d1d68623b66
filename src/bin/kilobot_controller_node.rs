//! LUT controllers as ROS 2 nodes: `kilobot_controller_node exp1a --setting N --robots 0-49`
//! hosts one node per robot in this process, each with a set_lut service.

use clap::Parser;
use kilobots::cli::{fail, resolve};
use kilobots::experiment::Overrides;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The kilobots LUT controller node(s).
#[derive(Parser, Debug)]
#[command(name = "kilobot_controller_node", version)]
struct Args {
    /// A preset name or a YAML config file (for the task, the setting and the robot count).
    experiment: String,
    /// The setting whose situation index picks the LUT row (default: the experiment's first).
    #[arg(long, short = 's')]
    setting: Option<String>,
    /// Which robots to control, e.g. 0-49 or 0-4,7 (default: all).
    #[arg(long)]
    robots: Option<String>,
    /// Robots to leave to another controller (subtracted from --robots), e.g. 3,7.
    #[arg(long, default_value = "")]
    except: String,
    /// The number of robots in the swarm, if not the experiment's.
    #[arg(long)]
    robot_count: Option<usize>,
    /// Let DDS use every network interface (default: loopback only).
    #[arg(long)]
    lan: bool,
}

fn main() -> ExitCode {
    let args = Args::parse_from(kilobot_ros::args::strip_ros_args(std::env::args()));
    let prepared = (|| {
        let o = Overrides {
            settings: args.setting.iter().cloned().collect(),
            robots: args.robot_count,
            ..Overrides::default()
        };
        let cfg = resolve(&args.experiment, &o)?;
        let n = cfg.sim.robots.count;
        let mut robots = match &args.robots {
            Some(spec) => kilobot_ros::args::parse_robots(spec, n).map_err(|e| format!("--robots: {e}"))?,
            None => (0..n).collect(),
        };
        let except = kilobot_ros::args::parse_robots(&args.except, n).map_err(|e| format!("--except: {e}"))?;
        robots.retain(|r| !except.contains(r));
        if robots.is_empty() {
            return Err("--robots: the list is empty".to_string());
        }
        Ok::<_, String>((cfg.index(&cfg.parsed_settings()[0]), robots))
    })();
    let (index, robots) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let run = || -> kilobot_ros::Result<()> {
        let ctx = kilobot_ros::net::context(kilobot_ros::net::Reach::from_env(args.lan))?;
        let mut host = kilobot_ros::controller_node::ControllerHost::new(&ctx, &robots, index)?;
        eprintln!("kilobot_controller_node: controlling {} robots", robots.len());
        host.spin(&Arc::new(AtomicBool::new(false)))
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
