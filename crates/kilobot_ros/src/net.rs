//! DDS participants: on loopback unless the user asks for the LAN, on the
//! domain `ROS_DOMAIN_ID` names (ros2-client's own `Context::new` ignores it).

use crate::security::Enclave;
use crate::{Result, RosError, ctx};
use ros2_client::dds::Context;
pub use ros2_client::distributions::RosDistro;
use rustdds::DomainParticipantBuilder;
use std::net::{IpAddr, Ipv4Addr};

/// Where DDS may talk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// 127.0.0.1 only: the default, for tests and single-machine runs.
    Localhost,
    /// Every interface, as plain ROS 2 does; only when asked for.
    Lan,
    /// Only the interface with this address (e.g. the link to the other
    /// hosts of a run), discovery included.
    Address(Ipv4Addr),
}

impl Reach {
    /// Localhost unless `lan` or the environment asks for more
    /// (`ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`); `ROS_LOCALHOST_ONLY=1`
    /// forces localhost.
    pub fn from_env(lan: bool) -> Reach {
        let env = |k: &str| std::env::var(k).unwrap_or_default();
        if env("ROS_LOCALHOST_ONLY") == "1" || env("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST" {
            return Reach::Localhost;
        }
        if lan || env("ROS_AUTOMATIC_DISCOVERY_RANGE") == "SUBNET" { Reach::Lan } else { Reach::Localhost }
    }
}

/// The ROS 2 distribution the graph's other nodes run, named on the
/// command line (`--ros-distro`); None: `ROS_DISTRO`'s.
static DISTRO_FLAG: std::sync::Mutex<Option<RosDistro>> = std::sync::Mutex::new(None);

/// The distribution a name stands for (`ROS_DISTRO`'s values): what
/// matters is the layout of `ros_discovery_info`'s ids, 24 bytes up to
/// Humble (foxy and galactic included), 16 from Iron on (rolling is the
/// newest). None for a name we do not know.
pub fn ros_distro_named(name: &str) -> Option<RosDistro> {
    Some(match name.trim().to_ascii_lowercase().as_str() {
        "foxy" | "galactic" => RosDistro::Galactic,
        "humble" => RosDistro::Humble,
        "iron" => RosDistro::Iron,
        "jazzy" => RosDistro::Jazzy,
        "kilted" => RosDistro::Kilted,
        "lyrical" | "rolling" => RosDistro::Lyrical,
        _ => return None,
    })
}

/// `--ros-distro`'s parser: a distribution's name, or an error listing them.
pub fn parse_ros_distro(name: &str) -> std::result::Result<RosDistro, String> {
    ros_distro_named(name).ok_or_else(|| {
        format!(
            "'{name}' is not a ROS 2 distribution: one of foxy, galactic, humble, iron, jazzy, kilted, lyrical, rolling"
        )
    })
}

/// Speaks `distro`'s layout from now on, whatever `ROS_DISTRO` says (the
/// `--ros-distro` flag).
pub fn speak_ros_distro(distro: RosDistro) {
    *DISTRO_FLAG.lock().unwrap_or_else(|e| e.into_inner()) = Some(distro);
}

/// The distribution whose layout our participants speak: `--ros-distro`,
/// else `ROS_DISTRO` (which every ROS 2 `setup.bash` sets), else Jazzy; a
/// `ROS_DISTRO` we do not know is a distribution newer than we do, with
/// Jazzy's layout.
pub fn ros_distro() -> RosDistro {
    if let Some(d) = *DISTRO_FLAG.lock().unwrap_or_else(|e| e.into_inner()) {
        return d;
    }
    std::env::var("ROS_DISTRO").ok().and_then(|name| ros_distro_named(&name)).unwrap_or(RosDistro::Jazzy)
}

/// The domain of `ROS_DOMAIN_ID` (0 when unset).
pub fn domain_id() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| RosError::Environment(format!("ROS_DOMAIN_ID={s}: must be a number from 0 to 232"))),
    }
}

/// How many same-host participants each one probes: all RTPS allows on one host.
pub const SAME_HOST_PEERS: u16 = 120;

/// The participant lease every node announces: a peer forgets a process
/// that died this long after its last announcement (it announces every
/// 2 s), and until then the writers that count the dead process's readers
/// hold back new samples once their send windows fill. Cyclone DDS's
/// default (rustdds's is 50 s), so that a graph recovers from a killed
/// node in seconds instead of about a minute.
pub const LEASE: std::time::Duration = std::time::Duration::from_secs(10);

/// A ROS 2 context on a fresh DDS participant, on the domain of `ROS_DOMAIN_ID`.
pub fn context(reach: Reach) -> Result<Context> {
    context_on(reach, domain_id()?)
}

/// A ROS 2 context on a fresh DDS participant on `domain`.
pub fn context_on(reach: Reach, domain: u16) -> Result<Context> {
    secure_context_on(reach, domain, None)
}

/// A ROS 2 context on a fresh participant, on the domain of
/// `ROS_DOMAIN_ID`, secured with `enclave` when there is one (rustdds's
/// DDS Security plugins: authentication, access control, encryption).
pub fn secure_context(reach: Reach, enclave: Option<&Enclave>) -> Result<Context> {
    secure_context_on(reach, domain_id()?, enclave)
}

/// [`secure_context`] on `domain`.
pub fn secure_context_on(reach: Reach, domain: u16, enclave: Option<&Enclave>) -> Result<Context> {
    // Every participant probes all 120 participant ids of this host, so that
    // a graph of many processes finds itself without loopback multicast
    // (rustdds probes 12 by default; vendor/patches/rustdds/01-same-host-peer-count.patch).
    // The participant's USER_DATA as Jazzy's RMWs write it: the enclave,
    // `/` when not secured.
    let user_data = enclave.map_or(b"enclave=/;".to_vec(), Enclave::user_data);
    let mut b = DomainParticipantBuilder::new(domain)
        .same_host_peer_count(SAME_HOST_PEERS)
        .user_data(user_data)
        .lease_duration(LEASE);
    if let Some(e) = enclave {
        // The file names rmw uses in an enclave folder; keys are not encrypted (as SROS2 writes them).
        b = b.builtin_security(rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
            &e.dir,
            String::new(),
        ));
    }
    match reach {
        // Binds 127.0.0.1 only and opens no multicast socket (the patch).
        Reach::Localhost => b = b.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]),
        Reach::Address(a) => b = b.with_only_networks([IpAddr::V4(a)]),
        Reach::Lan => {}
    }
    // ros_discovery_info's ids in the layout of the graph's distribution.
    ros2_client::gid::set_wire_distro(ros_distro());
    let dp = b.build().map_err(ctx("creating the DDS participant"))?;
    announce_type_hashes(&dp);
    Context::from_domain_participant(dp).map_err(ctx("creating the ROS 2 context"))
}

/// Every endpoint of a type we know announces its RIHS01 hash in its
/// USER_DATA, `typehash=RIHS01_...;`, as Jazzy's RMWs do (`ros2 topic info
/// -v` shows it; a Jazzy peer compares it): a topic's the hash of its
/// message type, a service's request and reply endpoints both the hash of
/// the service type. ros2-client's own ParameterEvent and discovery topics
/// announce none.
fn announce_type_hashes(dp: &rustdds::DomainParticipant) {
    use kilobot_msgs::definitions::{OURS, SERVICES, STANDARD, TOOLS};
    let user_data = |hash: String| format!("typehash={hash};").into_bytes();
    for (ros_type, _) in OURS.iter().chain(STANDARD).chain(TOOLS) {
        let (Some(hash), Some((pkg, name))) =
            (kilobot_msgs::type_hash::rihs01(ros_type), kilobot_msgs::package_and_name(ros_type))
        else {
            continue;
        };
        let dds = ros2_client::MessageTypeName::new(pkg, name).dds_msg_type();
        dp.set_type_user_data(&dds, user_data(hash));
    }
    for (srv_type, _) in SERVICES {
        let (Some(hash), Some((pkg, name))) =
            (kilobot_msgs::type_hash::rihs01_service(srv_type), kilobot_msgs::package_and_name(srv_type))
        else {
            continue;
        };
        let service = ros2_client::ServiceTypeName::new(pkg, name);
        dp.set_type_user_data(&service.dds_request_type(), user_data(hash.clone()));
        dp.set_type_user_data(&service.dds_response_type(), user_data(hash));
    }
}

/// rmw_zenoh's default router endpoint, where its nodes look for a router.
pub const ZENOH_ROUTER: &str = "tcp/localhost:7447";

/// How a process joins a Zenoh graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ZenohOptions {
    /// The router to connect to (rmw_zenoh's default: [`ZENOH_ROUTER`]).
    pub connect: String,
    /// Also be that router, in this process (`--zenoh-router`): it listens
    /// on `connect`, so that other processes (and rmw_zenoh nodes) connect.
    pub serve_router: bool,
}

impl Default for ZenohOptions {
    fn default() -> ZenohOptions {
        ZenohOptions { connect: ZENOH_ROUTER.to_string(), serve_router: false }
    }
}

/// The Zenoh router this process serves, if it serves one (dropping it
/// closes it).
#[derive(Default)]
pub struct ZenohRouter {
    #[cfg(feature = "zenoh")]
    _session: Option<zenoh::Session>,
}

/// Serves a Zenoh router when `opts.serve_router` asks for one, listening
/// on `opts.connect` (e.g. `tcp/localhost:7447`) and scouting nothing on
/// the network: peers reach it by connecting. Otherwise none.
/// `ZENOH_ROUTER_CONFIG_URI` (a router configuration file, as `rmw_zenohd`
/// reads it) replaces that configuration: rmw_zenoh's multi-host setup, a
/// router on each host that also listens on the host's address or
/// connects to the other hosts' routers.
pub fn serve_zenoh_router(opts: &ZenohOptions) -> Result<ZenohRouter> {
    if !opts.serve_router {
        return Ok(ZenohRouter::default());
    }
    zenoh_router(&opts.connect)
}

#[cfg(feature = "zenoh")]
fn zenoh_router(endpoint: &str) -> Result<ZenohRouter> {
    use zenoh::Wait;
    let (config, what) = match std::env::var("ZENOH_ROUTER_CONFIG_URI") {
        Ok(file) if !file.trim().is_empty() => {
            let config = zenoh::Config::from_file(&file)
                .map_err(|e| RosError::Environment(format!("ZENOH_ROUTER_CONFIG_URI={file}: {e}")))?;
            (config, format!("as ZENOH_ROUTER_CONFIG_URI={file} configures it"))
        }
        _ => {
            let json = format!(
                r#"{{ mode: "router", listen: {{ endpoints: [{endpoint:?}] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"#
            );
            let config = zenoh::Config::from_json5(&json)
                .map_err(|e| RosError::Environment(format!("Zenoh router endpoint '{endpoint}': {e}")))?;
            (config, format!("on {endpoint}"))
        }
    };
    let session = zenoh::open(config)
        .wait()
        .map_err(|e| RosError::Environment(format!("starting a Zenoh router {what}: {e}")))?;
    Ok(ZenohRouter { _session: Some(session) })
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_router(_: &str) -> Result<ZenohRouter> {
    Err(no_zenoh())
}

/// The refusal of a build without Zenoh.
#[cfg(not(feature = "zenoh"))]
pub(crate) fn no_zenoh() -> RosError {
    RosError::Environment("--rmw zenoh: this build has no Zenoh (kilobot_ros's `zenoh` feature)".into())
}

/// A ROS 2 context on a fresh Zenoh session, on the domain of
/// `ROS_DOMAIN_ID`, as an rmw_zenoh node opens one: a peer that listens on
/// loopback only, scouts nothing by multicast and connects to the router
/// `opts.connect`. `ZENOH_SESSION_CONFIG_URI` (a config file) replaces
/// this configuration and `ZENOH_CONFIG_OVERRIDE` (`key=value;...`) amends
/// it, as they do for rmw_zenoh.
#[cfg(feature = "zenoh")]
pub fn zenoh_context(opts: &ZenohOptions) -> Result<ros2_client::zenoh::Context> {
    zenoh_context_on(opts, domain_id()?)
}

/// [`zenoh_context`] on `domain`.
#[cfg(feature = "zenoh")]
pub fn zenoh_context_on(opts: &ZenohOptions, domain: u16) -> Result<ros2_client::zenoh::Context> {
    register_zenoh_type_hashes();
    let mut options = ros2_client::zenoh::ContextOptions::new().domain_id(domain);
    if std::env::var("ZENOH_SESSION_CONFIG_URI").is_ok_and(|u| !u.trim().is_empty()) {
        // The backend reads the file and the overrides itself.
        return ros2_client::zenoh::Context::with_options(options).map_err(ctx("opening the Zenoh session"));
    }
    let endpoint = &opts.connect;
    let json = format!(
        r#"{{ mode: "peer", connect: {{ endpoints: [{endpoint:?}] }}, listen: {{ endpoints: ["tcp/127.0.0.1:0"] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"#
    );
    let mut config = zenoh::Config::from_json5(&json)
        .map_err(|e| RosError::Environment(format!("Zenoh router endpoint '{endpoint}': {e}")))?;
    for entry in std::env::var("ZENOH_CONFIG_OVERRIDE").unwrap_or_default().split(';').map(str::trim) {
        if entry.is_empty() {
            continue;
        }
        let (key, value) = entry
            .split_once('=')
            .ok_or_else(|| RosError::Environment(format!("ZENOH_CONFIG_OVERRIDE: '{entry}' is not key=value")))?;
        config
            .insert_json5(key.trim(), value.trim())
            .map_err(|e| RosError::Environment(format!("ZENOH_CONFIG_OVERRIDE: {key}: {e}")))?;
    }
    options = options.zenoh_config(config);
    ros2_client::zenoh::Context::with_options(options).map_err(ctx("opening the Zenoh session"))
}

/// Our types' RIHS01 hashes in every Zenoh key expression and liveliness
/// token, as rmw_zenoh puts them (a topic's the hash of its message type, a
/// service's the hash of the service type).
#[cfg(feature = "zenoh")]
fn register_zenoh_type_hashes() {
    use kilobot_msgs::definitions::{OURS, SERVICES, STANDARD, TOOLS};
    for (ros_type, _) in OURS.iter().chain(STANDARD).chain(TOOLS) {
        if let (Some(hash), Some((pkg, name))) =
            (kilobot_msgs::type_hash::rihs01(ros_type), kilobot_msgs::package_and_name(ros_type))
        {
            ros2_client::zenoh::register_type_hash(&ros2_client::MessageTypeName::new(pkg, name).dds_msg_type(), &hash);
        }
    }
    for (srv_type, _) in SERVICES {
        if let (Some(hash), Some((pkg, name))) =
            (kilobot_msgs::type_hash::rihs01_service(srv_type), kilobot_msgs::package_and_name(srv_type))
        {
            let service = ros2_client::ServiceTypeName::new(pkg, name);
            ros2_client::zenoh::register_type_hash(&service.dds_service_type(), &hash);
        }
    }
}
