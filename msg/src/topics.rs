//! The graph's topics and services, in one table: each topic's name, its
//! message type and how it is delivered. The simulator node, the controller
//! nodes, the GA, the recorder, the replay and the bag writer all take
//! names and types from here; `kilobot_ros::qos` turns a [`Delivery`] into
//! a DDS QoS profile.

/// `/clock`: simulated time, rosgraph_msgs/Clock.
pub const CLOCK: &str = "/clock";
/// Every robot's pose.
pub const POSES: &str = "/kilobots/poses";
/// Robots coloured by cluster, and the lights.
pub const MARKERS: &str = "/kilobots/markers";
/// The walls, latched.
pub const ARENA: &str = "/kilobots/arena";
/// Where the lights are and which are on.
pub const LIGHTS: &str = "/kilobots/lights";
/// Every robot's readings of a tick, in one message (the swarm fast path).
pub const SWARM_READINGS: &str = "/kilobots/swarm_readings";
/// One controller host's commands of a tick, in one message (the swarm fast path).
pub const SWARM_COMMANDS: &str = "/kilobots/swarm_commands";
/// The simulator's health once a second while it evaluates: a heartbeat.
pub const HEARTBEAT: &str = "/kilobots/heartbeat";
/// Dropped samples per topic and reason, after each evaluation.
pub const DIAGNOSTICS: &str = "/kilobots/diagnostics";
/// The GA's statistics of each generation.
pub const GENERATION: &str = "/ga/generation";
/// The GA's LUTs and fitness of each generation.
pub const POPULATION: &str = "/ga/population";
/// Every simulator worker announces itself here once a second (graph-wide, never namespaced).
pub const WORKERS: &str = "/kilobots/workers";
/// The simulator's services live in this namespace (`/kilobots/evaluate`, `/kilobots/reset`).
pub const SIMULATOR_NAMESPACE: &str = "/kilobots";
/// The simulator's evaluate service (in [`SIMULATOR_NAMESPACE`]).
pub const EVALUATE: &str = "evaluate";
/// The simulator's reset service (in [`SIMULATOR_NAMESPACE`]).
pub const RESET: &str = "reset";
/// Each LUT controller's service (in its robot's namespace).
pub const SET_LUT: &str = "set_lut";

/// The namespace of robot `i`: `/kilobot_<i>`.
pub fn robot_namespace(i: usize) -> String {
    format!("/kilobot_{i}")
}

/// Where a simulator worker's names live: every topic and service of its
/// graph (robots, simulator services, clock, poses, ...) under one prefix,
/// e.g. `/sim_3/kilobot_0/light`, `/sim_3/kilobots/evaluate`. The empty
/// namespace ([`Namespace::default`]) keeps today's bare names. The GA's
/// topics and [`WORKERS`] are graph-wide and never namespaced.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Namespace(String);

/// Why a namespace cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NamespaceError(pub String);

impl std::fmt::Display for NamespaceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "namespace '{}': one ROS name of letters, digits and '_', starting with a letter (e.g. sim_3)",
            self.0
        )
    }
}

impl std::error::Error for NamespaceError {}

impl Namespace {
    /// `sim_3` or `/sim_3` (one level, a ROS name: a letter, then letters,
    /// digits and single underscores); the empty string or `/` for bare names.
    pub fn parse(s: &str) -> Result<Namespace, NamespaceError> {
        let name = s.strip_prefix('/').unwrap_or(s);
        if name.is_empty() {
            return Ok(Namespace::default());
        }
        let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !name.contains("__")
            && !name.ends_with('_');
        if ok { Ok(Namespace(format!("/{name}"))) } else { Err(NamespaceError(s.to_string())) }
    }

    /// `full` (an absolute name such as `/kilobots/evaluate`) inside this namespace.
    pub fn resolve(&self, full: &str) -> String {
        format!("{}{full}", self.0)
    }

    /// `/sim_3`, or empty for bare names.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether names are bare (no prefix).
    pub fn is_bare(&self) -> bool {
        self.0.is_empty()
    }
}

impl std::fmt::Display for Namespace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_empty() { f.write_str("(bare names)") } else { f.write_str(&self.0) }
    }
}

/// How a topic is delivered: the QoS class both ends use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Reliable, volatile, a small depth: one message per tick, answered.
    Lockstep,
    /// Reliable, volatile, deeper: what viewers and recorders read.
    Stream,
    /// Reliable, transient local, depth 1: late joiners get the last one.
    Latched,
}

impl Delivery {
    /// The history depth both ends keep (KeepLast).
    pub fn depth(self) -> usize {
        match self {
            Delivery::Lockstep => 16,
            Delivery::Stream => 100,
            Delivery::Latched => 1,
        }
    }

    /// Whether late joiners get the last samples (transient local) or only new ones (volatile).
    pub fn transient_local(self) -> bool {
        self == Delivery::Latched
    }

    /// The profile as rosbag2 (metadata version 9, Jazzy) records an
    /// offered QoS: a YAML list of one profile, with rosbag2's keys and
    /// values. Reliable always; deadline, lifespan and lease infinite.
    ///
    /// Written in YAML's flow style, on one line: the same data as
    /// rosbag2's block style for every YAML reader, in 300 bytes instead
    /// of 500 (a bag of 5000 robots has 15 000 topics, and its
    /// `metadata.yaml` text is held three times over while it is written).
    pub fn rosbag2_qos_yaml(self) -> String {
        const INFINITE: &str = "{sec: 9223372036, nsec: 854775807}";
        let durability = if self.transient_local() { "transient_local" } else { "volatile" };
        format!(
            "[{{history: keep_last, depth: {}, reliability: reliable, durability: {durability}, deadline: {INFINITE}, lifespan: {INFINITE}, liveliness: automatic, liveliness_lease_duration: {INFINITE}, avoid_ros_namespace_conventions: false}}]",
            self.depth()
        )
    }
}

/// A robot's own topics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RobotTopic {
    /// Its light reading, from the simulator.
    Light,
    /// Its neighbour distances, from the simulator.
    Neighbours,
    /// Its motor command, from its controller.
    MotorCmd,
}

impl RobotTopic {
    pub const ALL: [RobotTopic; 3] = [RobotTopic::Light, RobotTopic::Neighbours, RobotTopic::MotorCmd];

    /// The name inside the robot's namespace.
    pub fn base_name(self) -> &'static str {
        match self {
            RobotTopic::Light => "light",
            RobotTopic::Neighbours => "neighbours",
            RobotTopic::MotorCmd => "motor_cmd",
        }
    }
}

/// Every topic of the graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Topic {
    Clock,
    Poses,
    Markers,
    Arena,
    Lights,
    Diagnostics,
    Generation,
    Population,
    /// Every robot's readings in one message: the same values as the
    /// robots' light and neighbours topics, in bulk.
    SwarmReadings,
    /// One controller host's commands in one message: the same values as
    /// its robots' motor_cmd topics, in bulk.
    SwarmCommands,
    /// The diagnostics so far, once a second of wall-clock time while an
    /// evaluation runs: a running simulator is never quiet for long.
    Heartbeat,
    /// The simulator workers' announcements, graph-wide.
    Workers,
    /// Robot i's topic.
    Robot(usize, RobotTopic),
}

impl Topic {
    /// The graph-wide topics, in the order a graph lists them.
    pub const SHARED: [Topic; 8] = [
        Topic::Clock,
        Topic::Poses,
        Topic::Markers,
        Topic::Arena,
        Topic::Lights,
        Topic::Diagnostics,
        Topic::Generation,
        Topic::Population,
    ];

    /// Topics a bag does not record: the swarm fast path's (bulk copies of
    /// the per-robot traffic: a bag keeps the per-robot view, whichever
    /// path carried it) and the heartbeat (paced by the wall clock).
    /// The workers' announcements are paced by the wall clock as well.
    pub const UNRECORDED: [Topic; 4] = [Topic::SwarmReadings, Topic::SwarmCommands, Topic::Heartbeat, Topic::Workers];

    /// Every topic a bag of a graph of `robots` robots records: the shared
    /// ones, then each robot's light, neighbours and motor_cmd.
    pub fn of_graph(robots: usize) -> Vec<Topic> {
        let mut t = Topic::SHARED.to_vec();
        for i in 0..robots {
            t.extend(RobotTopic::ALL.map(|r| Topic::Robot(i, r)));
        }
        t
    }

    /// The full name inside worker namespace `ns`, e.g.
    /// `/sim_3/kilobot_3/light`; the graph-wide topics (the GA's, the
    /// workers') keep their bare names.
    pub fn name_in(self, ns: &Namespace) -> String {
        match self {
            Topic::Generation | Topic::Population | Topic::Workers => self.name(),
            _ => ns.resolve(&self.name()),
        }
    }

    /// The full name, e.g. `/kilobots/poses` or `/kilobot_3/light`.
    pub fn name(self) -> String {
        match self {
            Topic::Robot(i, r) => format!("{}/{}", robot_namespace(i), r.base_name()),
            shared => shared.shared_name().to_string(),
        }
    }

    fn shared_name(self) -> &'static str {
        match self {
            Topic::Clock => CLOCK,
            Topic::Poses => POSES,
            Topic::Markers => MARKERS,
            Topic::Arena => ARENA,
            Topic::Lights => LIGHTS,
            Topic::Diagnostics => DIAGNOSTICS,
            Topic::Generation => GENERATION,
            Topic::Population => POPULATION,
            Topic::SwarmReadings => SWARM_READINGS,
            Topic::SwarmCommands => SWARM_COMMANDS,
            Topic::Heartbeat => HEARTBEAT,
            Topic::Workers => WORKERS,
            Topic::Robot(..) => unreachable!("robot topics have no shared name"),
        }
    }

    /// The topic of a full name, if the graph has one of that name.
    pub fn parse(name: &str) -> Option<Topic> {
        if let Some(t) = Topic::SHARED.into_iter().chain(Topic::UNRECORDED).find(|t| t.shared_name() == name) {
            return Some(t);
        }
        let (ns, base) = name.strip_prefix("/kilobot_")?.split_once('/')?;
        let i: usize = ns.parse().ok().filter(|_| !ns.starts_with('+') && (ns == "0" || !ns.starts_with('0')))?;
        let r = RobotTopic::ALL.into_iter().find(|r| r.base_name() == base)?;
        Some(Topic::Robot(i, r))
    }

    /// The ROS 2 type it carries.
    pub fn ros_type(self) -> &'static str {
        use crate::*;
        match self {
            Topic::Clock => Clock::ROS_TYPE,
            Topic::Poses => PoseArray::ROS_TYPE,
            Topic::Markers | Topic::Arena => MarkerArray::ROS_TYPE,
            Topic::Lights => Lights::ROS_TYPE,
            Topic::Diagnostics | Topic::Heartbeat => Diagnostics::ROS_TYPE,
            Topic::Generation => GenerationStats::ROS_TYPE,
            Topic::Population => Population::ROS_TYPE,
            Topic::SwarmReadings => SwarmReadings::ROS_TYPE,
            Topic::SwarmCommands => SwarmCommands::ROS_TYPE,
            Topic::Workers => Worker::ROS_TYPE,
            Topic::Robot(_, RobotTopic::Light) => LightReading::ROS_TYPE,
            Topic::Robot(_, RobotTopic::Neighbours) => Neighbours::ROS_TYPE,
            Topic::Robot(_, RobotTopic::MotorCmd) => MotorCommand::ROS_TYPE,
        }
    }

    /// How it is delivered.
    pub fn delivery(self) -> Delivery {
        match self {
            Topic::Arena => Delivery::Latched,
            Topic::Robot(..) | Topic::SwarmReadings | Topic::SwarmCommands => Delivery::Lockstep,
            _ => Delivery::Stream,
        }
    }

    /// Whether it carries an evaluation's tick-by-tick traffic (what a
    /// record mode switches on and off), as opposed to the arena, the
    /// diagnostics and the GA's topics, which are always recorded.
    pub fn is_traffic(self) -> bool {
        !matches!(self, Topic::Arena | Topic::Diagnostics | Topic::Generation | Topic::Population)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_is_written_as_rosbag2_writes_it() {
        let q = Delivery::Latched.rosbag2_qos_yaml();
        assert!(
            q.starts_with("[{history: keep_last, depth: 1, reliability: reliable, durability: transient_local, "),
            "{q}"
        );
        assert!(q.contains(", deadline: {sec: 9223372036, nsec: 854775807}, "), "{q}");
        assert!(q.ends_with(", avoid_ros_namespace_conventions: false}]"), "{q}");
        assert!(
            Delivery::Lockstep.rosbag2_qos_yaml().contains("depth: 16, reliability: reliable, durability: volatile")
        );
    }

    #[test]
    fn every_topic_parses_back_from_its_name() {
        for t in Topic::of_graph(12).into_iter().chain(Topic::UNRECORDED) {
            assert_eq!(Topic::parse(&t.name()), Some(t), "{}", t.name());
            assert!(crate::definitions::ros2msg_schema(t.ros_type()).is_some(), "{t:?}: no definition");
        }
        assert_eq!(Topic::of_graph(2).len(), 8 + 6);
        assert_eq!(Topic::Robot(3, RobotTopic::MotorCmd).name(), "/kilobot_3/motor_cmd");
        let sim3 = Namespace::parse("sim_3").unwrap();
        assert_eq!(Topic::Robot(0, RobotTopic::Light).name_in(&sim3), "/sim_3/kilobot_0/light");
        assert_eq!(Topic::Generation.name_in(&sim3), "/ga/generation");
        assert_eq!(Namespace::parse("/sim_3"), Ok(sim3));
        assert!(Namespace::parse("").unwrap().is_bare());
        for bad in ["3sim", "sim/3", "sim-3", "sim__3", "sim_", " sim"] {
            assert!(Namespace::parse(bad).is_err(), "{bad}");
        }
        for bad in ["/kilobot_x/light", "/kilobot_03/light", "/kilobot_1/speed", "/kilobots/pose", "/kilobot_+1/light"]
        {
            assert_eq!(Topic::parse(bad), None, "{bad}");
        }
    }
}
