//! LUT controllers as ROS 2 nodes: `kilobot_controller_node exp1a --setting N --robots 0-49`
//! hosts one node per robot in this process, each with a set_lut service.

use clap::Parser;
use kilobot_evolve::exit::{BadArgument, Failure, exit_code};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting, SimOverrides};
use kilobot_ros::args::{ReachArgs, WorkerArgs, parse_robots, ros_args_enclave, strip_ros_args};
use kilobot_ros::controller_node::{ControllerHost, Lockstep};
use kilobot_ros::security::Role;
use kilobot_ros::security::permissions::{CONTROLLERS_ENCLAVE, Robots};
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
    setting: Option<Setting>,
    /// Which robots to control, e.g. 0-49 or 0-4,7 (default: all).
    #[arg(long)]
    robots: Option<String>,
    /// Robots to leave to another controller (subtracted from --robots), e.g. 3,7.
    #[arg(long, default_value = "")]
    except: String,
    /// The number of robots in the swarm, if not the experiment's.
    #[arg(long)]
    robot_count: Option<usize>,
    #[command(flatten)]
    reach: ReachArgs,
    #[command(flatten)]
    worker: WorkerArgs,
    /// How to talk to the simulator: one message per tick for all these
    /// robots (swarm), or each robot on its own topics (per-robot).
    #[arg(long, value_enum, default_value_t = Lockstep::Swarm)]
    lockstep: Lockstep,
}

fn run(args: Args) -> Result<ExitCode, Failure> {
    let o = Overrides {
        settings: args.setting.into_iter().collect(),
        sim: SimOverrides { robots: args.robot_count, ..SimOverrides::default() },
        ..Overrides::default()
    };
    let cfg = ExperimentConfig::resolve(&args.experiment, &o).map_err(Failure::usage)?;
    let n = cfg.sim.robots.count;
    let mut robots = match &args.robots {
        Some(spec) => parse_robots(spec, n).map_err(|e| Failure::usage(e.for_flag("--robots")))?,
        None => (0..n).collect(),
    };
    let except = parse_robots(&args.except, n).map_err(|e| Failure::usage(e.for_flag("--except")))?;
    robots.retain(|r| !except.contains(r));
    if robots.is_empty() {
        return Err(Failure::usage(BadArgument::new("--robots", "the list is empty")));
    }
    let index = cfg.index(&cfg.settings[0]);
    let security = args.reach.security().map_err(Failure::usage)?;
    let role = Role::Controllers(Robots::Only(robots.clone()));
    let enclave = security
        .enclave_for(CONTROLLERS_ENCLAVE, &role, args.worker.namespace.as_str(), &Robots::Only((0..n).collect()))
        .map_err(Failure::usage)?;
    let (ctx, _router) = args.reach.participant(enclave.as_ref()).map_err(Failure::runtime)?;
    let mut host =
        ControllerHost::new(&ctx, &args.worker.namespace, &robots, index, args.lockstep).map_err(Failure::runtime)?;
    eprintln!("kilobot_controller_node: controlling {} robots", robots.len());
    host.spin(&Arc::new(AtomicBool::new(false))).map_err(Failure::runtime)?;
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let mut args = Args::parse_from(strip_ros_args(std::env::args()));
    args.reach.enclave = args.reach.enclave.or_else(|| ros_args_enclave(std::env::args()));
    exit_code(run(args))
}
