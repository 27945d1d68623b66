//! The simulator as a ROS 2 node: `kilobot_sim_node exp1a --setting N`.
//! Serves /kilobots/reset and /kilobots/evaluate until killed.

use clap::Parser;
use kilobot_evolve::exit::{Failure, exit_code};
use kilobot_evolve::{ExperimentConfig, RunOptions, Setting};
use kilobot_ros::args::{GraphArgs, WorkerArgs, ros_args_enclave, strip_ros_args};
use kilobot_ros::security::Role;
use kilobot_ros::security::permissions::{Robots, SIM_ENCLAVE};
use kilobot_ros::sim_node::{SimNode, SimNodeOptions};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The kilobots simulator node (lockstep with the controller nodes).
#[derive(Parser, Debug)]
#[command(name = "kilobot_sim_node", version)]
struct Args {
    /// A preset name or a YAML config file.
    experiment: String,
    /// The setting whose situation index scores the fitness (default: the experiment's first).
    #[arg(long, short = 's')]
    setting: Option<Setting>,
    /// Free-running demo mode: real time (one tick per 0.1 s), each robot
    /// driving with its last command, evaluations one after the other.
    #[arg(long)]
    realtime: bool,
    /// Milliseconds to wait for a robot's command for a tick; after that the
    /// evaluation ends, naming the silent robots (the GA asks for it again).
    #[arg(long, default_value_t = 2000)]
    tick_timeout_ms: u64,
    #[command(flatten)]
    graph: GraphArgs,
    #[command(flatten)]
    worker: WorkerArgs,
    #[command(flatten)]
    run: RunOptions,
    /// Every tick the node steps, shown live to Foxglove too.
    #[command(flatten)]
    live: kilobot_live::ServeArgs,
}

fn run(mut args: Args) -> Result<ExitCode, Failure> {
    args.run.overrides.settings = args.setting.into_iter().collect();
    let cfg = ExperimentConfig::resolve(&args.experiment, &args.run.overrides).map_err(Failure::usage)?;
    let setting = cfg.settings[0];
    let sim = cfg.simulation(&setting).map_err(Failure::usage)?;
    let opts = SimNodeOptions {
        tick_timeout: std::time::Duration::from_millis(args.tick_timeout_ms),
        ..SimNodeOptions::for_setting(&cfg, &setting, args.worker.namespace.clone())
    };
    let security = args.graph.security().map_err(Failure::usage)?;
    let robots = Robots::Only((0..cfg.sim.robots.count).collect());
    let enclave = security
        .enclave_for(SIM_ENCLAVE, &Role::Sim, args.worker.namespace.as_str(), &robots)
        .map_err(Failure::usage)?;
    let (ctx, _router) = args.graph.reach.participant(enclave.as_ref()).map_err(Failure::runtime)?;
    let mut node = SimNode::new(&ctx, sim, opts).map_err(Failure::runtime)?;
    if let Some(server) = kilobot_live::server::serve(&args.live, "kilobot_sim_node", &cfg).map_err(Failure::runtime)? {
        node.set_tap(Box::new(kilobot_live::stream::LiveTap::new(server.clone(), &cfg).map_err(Failure::runtime)?));
        server.announce();
    }
    let stop = Arc::new(AtomicBool::new(false));
    let mode = if args.realtime { "real time" } else { "serving /kilobots/evaluate" };
    if !args.run.quiet {
        let ns = &args.worker.namespace;
        eprintln!(
            "kilobot_sim_node: {} setting {setting}, {} robots, {mode}, namespace {ns}",
            cfg.name,
            node.robot_count()
        );
    }
    match args.realtime {
        true => node.run_realtime(cfg.seed, &stop),
        false => node.spin(&stop),
    }
    .map_err(Failure::runtime)?;
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let mut args = Args::parse_from(strip_ros_args(std::env::args()));
    args.graph.reach.enclave = args.graph.reach.enclave.or_else(|| ros_args_enclave(std::env::args()));
    exit_code(run(args))
}
