//! The simulator as a ROS 2 node: `kilobot_sim_node exp1a --setting N`.
//! Serves /kilobots/reset and /kilobots/evaluate until killed.

use clap::Parser;
use kilobots::cli::{CommonArgs, GraphArgs, fail, overrides, resolve};
use kilobots::setting::Setting;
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
    setting: Option<String>,
    /// Free-running demo mode: real time (one tick per 0.1 s), each robot
    /// driving with its last command, evaluations one after the other.
    #[arg(long)]
    realtime: bool,
    /// Milliseconds to wait for a robot's command before its motors are zero for that tick.
    #[arg(long, default_value_t = 2000)]
    tick_timeout_ms: u64,
    #[command(flatten)]
    graph: GraphArgs,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    let args = Args::parse_from(kilobot_ros::args::strip_ros_args(std::env::args()));
    let prepared = (|| {
        let cfg = resolve(&args.experiment, &overrides(args.setting.iter().cloned().collect(), &args.common))?;
        let setting: Setting = cfg.parsed_settings()[0];
        let sim = kilobots::ros::simulation(&cfg, &setting).map_err(|e| e.to_string())?;
        Ok::<_, String>((cfg, setting, sim))
    })();
    let (cfg, setting, sim) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let opts = kilobot_ros::sim_node::SimNodeOptions {
        tick_timeout: std::time::Duration::from_millis(args.tick_timeout_ms),
        fingerprint: kilobots::ros::fingerprint(&cfg, &setting),
        ..Default::default()
    };
    let run = || -> kilobot_ros::Result<()> {
        let ctx = kilobot_ros::net::context(args.graph.reach())?;
        let mut node = kilobot_ros::sim_node::SimNode::new(&ctx, sim, opts)?;
        let stop = Arc::new(AtomicBool::new(false));
        if args.realtime {
            eprintln!("kilobot_sim_node: {} setting {setting}, {} robots, real time", cfg.name, node.robot_count());
            return node.run_realtime(cfg.seed, &stop);
        }
        eprintln!(
            "kilobot_sim_node: {} setting {setting}, {} robots; serving /kilobots/evaluate",
            cfg.name,
            node.robot_count()
        );
        node.spin(&stop)
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
