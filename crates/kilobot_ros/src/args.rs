//! Command-line conventions shared by the node binaries and `kilobots`:
//! `--ros-args` stripping, robot lists, and the graph's own flags.

use crate::net::Reach;
use crate::security::{Security, SecurityError};
use kilobot_msgs::topics::Namespace;

/// Options of the ROS 2 graph, for every binary that starts or joins one.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GraphArgs {
    /// Robots that get no LUT controller from us (e.g. 3,7 or 0-4): drive
    /// them with your own node (see CONTROLLERS.md).
    #[arg(long, default_value = "")]
    pub external_robots: String,
    #[command(flatten)]
    pub reach: ReachArgs,
}

/// Where DDS may talk, for every binary that starts or joins a graph.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReachArgs {
    /// Let DDS use every network interface (default: loopback only).
    #[arg(long)]
    pub lan: bool,
    /// Let DDS use only the interface of this IPv4 address (implies
    /// --lan): e.g. the one link to the other hosts of a run.
    #[arg(long, value_name = "ADDR")]
    pub lan_address: Option<std::net::Ipv4Addr>,
    /// Run secured (DDS Security, as SROS2): every participant
    /// authenticates with its enclave of this keystore, its traffic
    /// encrypted; enforced. Without it, ROS_SECURITY_ENABLE=true and
    /// ROS_SECURITY_KEYSTORE do the same (ROS_SECURITY_STRATEGY=Enforce to
    /// enforce). Make one with `kilobots security create-keystore`.
    #[arg(long, value_name = "KEYSTORE")]
    pub secure: Option<std::path::PathBuf>,
    /// The enclave of every participant of this process (default: each
    /// node's own, /kilobots/sim, /kilobots/controllers, /kilobots/ga);
    /// ROS_SECURITY_ENCLAVE_OVERRIDE wins over it, as in ROS 2.
    #[arg(long, value_name = "NAME")]
    pub enclave: Option<String>,
    /// The ROS 2 distribution of the graph's other nodes, in whose layout
    /// `ros_discovery_info` is written (humble: 24-byte ids, so that
    /// `ros2 node list` on Humble lists ours; jazzy and later: 16).
    /// Default: ROS_DISTRO, as every ROS 2 setup.bash sets it, else jazzy.
    #[arg(long, value_name = "DISTRO", value_parser = crate::net::parse_ros_distro)]
    pub ros_distro: Option<crate::net::RosDistro>,
    /// The middleware: dds, or zenoh as rmw_zenoh_cpp speaks it (through a
    /// router). Default: what RMW_IMPLEMENTATION names (rmw_zenoh_cpp:
    /// zenoh), else dds.
    #[arg(long, value_enum)]
    pub rmw: Option<crate::rmw::Rmw>,
    /// With zenoh: the router to connect to (rmw_zenoh's default).
    #[arg(long, value_name = "ENDPOINT", default_value = crate::net::ZENOH_ROUTER)]
    pub zenoh_connect: String,
    /// With zenoh: also be that router, in this process, listening on the
    /// --zenoh-connect endpoint (as `ros2 run rmw_zenoh_cpp rmw_zenohd`).
    #[arg(long)]
    pub zenoh_router: bool,
}

impl ReachArgs {
    /// Where DDS may talk: the flags, then the environment. Also makes the
    /// process speak `--ros-distro`'s layout, when given
    /// ([`crate::net::speak_ros_distro`]): every binary asks where before
    /// it makes a participant.
    pub fn reach(&self) -> Reach {
        if let Some(d) = self.ros_distro {
            crate::net::speak_ros_distro(d);
        }
        match self.lan_address {
            Some(a) => Reach::Address(a),
            None => Reach::from_env(self.lan),
        }
    }

    /// Whether to run secured: `--secure`, then the SROS2 environment variables.
    pub fn security(&self) -> Result<Security, SecurityError> {
        Security::from_env(self.secure.as_deref(), self.enclave.as_deref())
    }

    /// The middleware: `--rmw`, then `RMW_IMPLEMENTATION`.
    pub fn rmw(&self) -> crate::Result<crate::rmw::Rmw> {
        match self.rmw {
            Some(r) => Ok(r),
            None => crate::rmw::Rmw::from_env(),
        }
    }

    /// A participant of this process on the middleware asked for: over DDS
    /// secured with `enclave` when there is one; over Zenoh connected to
    /// the router, and that router too when `--zenoh-router` asks (keep it
    /// as long as the participant).
    pub fn participant(
        &self,
        enclave: Option<&crate::security::Enclave>,
    ) -> crate::Result<(crate::rmw::Context, crate::net::ZenohRouter)> {
        match self.rmw()? {
            crate::rmw::Rmw::Dds => Ok((crate::net::secure_context(self.reach(), enclave)?.into(), Default::default())),
            crate::rmw::Rmw::Zenoh => {
                if enclave.is_some() {
                    return Err(crate::RosError::Environment(
                        "DDS Security (--secure, ROS_SECURITY_ENABLE): a Zenoh graph (--rmw zenoh) cannot be secured with it".into(),
                    ));
                }
                let router = crate::net::serve_zenoh_router(&self.zenoh())?;
                Ok((zenoh_participant(&self.zenoh())?, router))
            }
        }
    }

    /// How a Zenoh participant joins (`--zenoh-connect`, `--zenoh-router`).
    pub fn zenoh(&self) -> crate::net::ZenohOptions {
        crate::net::ZenohOptions { connect: self.zenoh_connect.clone(), serve_router: self.zenoh_router }
    }
}

/// The worker namespace of a simulator and its controllers.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct WorkerArgs {
    /// Put every topic and service of this simulator and its controllers
    /// under NS (e.g. sim_3: /sim_3/kilobot_0/light, /sim_3/kilobots/evaluate),
    /// so that several simulators share one DDS domain as workers of one GA
    /// (ga_node --workers). Default: bare names, one simulator.
    #[arg(long, default_value = "", value_name = "NS", value_parser = parse_namespace)]
    pub namespace: Namespace,
}

fn parse_namespace(s: &str) -> Result<Namespace, kilobot_msgs::topics::NamespaceError> {
    Namespace::parse(s)
}

impl GraphArgs {
    /// The external robots, validated against the robot count.
    pub fn external(&self, robots: usize) -> Result<Vec<usize>, RobotListError> {
        parse_robots(&self.external_robots, robots).map_err(|e| e.for_flag("--external-robots"))
    }

    /// Where DDS may talk: the flags, then the environment.
    pub fn reach(&self) -> Reach {
        self.reach.reach()
    }

    /// Whether to run secured: `--secure`, then the SROS2 environment variables.
    pub fn security(&self) -> Result<Security, SecurityError> {
        self.reach.security()
    }
}

/// How long the GA waits for a node that fell silent, for every binary that runs the GA over a graph.
#[derive(clap::Args, Debug, Clone)]
pub struct RejoinArgs {
    /// Seconds a controller or simulator that fell silent has to answer
    /// again before the run ends naming it.
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u64).range(1..=86_400))]
    pub rejoin_timeout: u64,
}

impl RejoinArgs {
    /// The GA's waits, with this rejoin bound.
    pub fn patience(&self) -> crate::client::Patience {
        crate::client::Patience { rejoin: std::time::Duration::from_secs(self.rejoin_timeout), ..Default::default() }
    }
}

/// A robot list that cannot be used, e.g. `--robots 0-60` with 50 robots.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{flag}robot list '{spec}': {why} (write e.g. 0-49 or 0-4,7)")]
pub struct RobotListError {
    /// The flag it came from, with `: ` after it, or empty.
    pub flag: String,
    pub spec: String,
    pub why: String,
}

impl RobotListError {
    /// The same error, naming the flag it came from.
    pub fn for_flag(mut self, flag: &str) -> RobotListError {
        self.flag = format!("{flag}: ");
        self
    }
}

/// Drops everything from `--ros-args` up to a closing `--` (or the end), as
/// ROS 2 node binaries do; the rest is ours.
pub fn strip_ros_args(args: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_ros = false;
    for a in args {
        if a == "--ros-args" {
            in_ros = true;
        } else if in_ros && a == "--" {
            in_ros = false;
        } else if !in_ros {
            out.push(a);
        }
    }
    out
}

/// The enclave given inside `--ros-args` (`--enclave NAME` or `-e NAME`),
/// as `ros2 run` and `ros2 launch` pass it to a node.
pub fn ros_args_enclave(args: impl IntoIterator<Item = String>) -> Option<String> {
    let mut in_ros = false;
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--ros-args" => in_ros = true,
            "--" if in_ros => in_ros = false,
            "--enclave" | "-e" if in_ros => return it.next(),
            _ => {}
        }
    }
    None
}

/// Parses a robot list such as `0-9`, `3`, `0-4,7,9-10` into sorted,
/// distinct indices, each below `count`.
pub fn parse_robots(spec: &str, count: usize) -> Result<Vec<usize>, RobotListError> {
    let bad = |why: String| RobotListError { flag: String::new(), spec: spec.to_string(), why };
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let a: usize = a.parse().map_err(|_| bad(format!("'{part}' is not a number or range")))?;
        let b: usize = b.parse().map_err(|_| bad(format!("'{part}' is not a number or range")))?;
        if a > b {
            return Err(bad(format!("'{part}' runs backwards")));
        }
        if b >= count {
            return Err(bad(format!("robot {b} does not exist: there are {count} robots, 0 to {}", count - 1)));
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Sorted robot indices written back as a robot list, the inverse of
/// [`parse_robots`]: `[0, 1, 2, 5]` is `0-2,5`.
pub fn robot_ranges(robots: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < robots.len() {
        let mut j = i;
        while j + 1 < robots.len() && robots[j + 1] == robots[j] + 1 {
            j += 1;
        }
        parts.push(if i == j { robots[i].to_string() } else { format!("{}-{}", robots[i], robots[j]) });
        i = j + 1;
    }
    parts.join(",")
}

#[cfg(feature = "zenoh")]
fn zenoh_participant(opts: &crate::net::ZenohOptions) -> crate::Result<crate::rmw::Context> {
    Ok(crate::net::zenoh_context(opts)?.into())
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_participant(_: &crate::net::ZenohOptions) -> crate::Result<crate::rmw::Context> {
    Err(crate::net::no_zenoh())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_args_are_stripped() {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(strip_ros_args(v(&["a", "--ros-args", "-r", "x:=y", "--", "b"])), v(&["a", "b"]));
        assert_eq!(strip_ros_args(v(&["a", "--ros-args", "-p", "q:=1"])), v(&["a"]));
        assert_eq!(ros_args_enclave(v(&["a", "--ros-args", "--enclave", "/k/sim", "--", "b"])), Some("/k/sim".into()));
        assert_eq!(ros_args_enclave(v(&["a", "--enclave", "/k/sim"])), None, "only inside --ros-args");
    }

    #[test]
    fn robot_lists() {
        assert_eq!(parse_robots("0-3,7,2", 10).unwrap(), vec![0, 1, 2, 3, 7]);
        assert!(parse_robots("0-10", 10).unwrap_err().to_string().contains("robot 10 does not exist"));
        assert!(parse_robots("5-2", 10).unwrap_err().to_string().contains("backwards"));
        assert!(parse_robots("x", 10).is_err());
        assert_eq!(robot_ranges(&[0, 1, 2, 5, 7, 8]), "0-2,5,7-8");
        assert_eq!(parse_robots(&robot_ranges(&[3, 4, 9]), 10).unwrap(), [3, 4, 9]);
    }
}
