//! Wire types of the kilobots ROS 2 graph.
//!
//! CDR is positional: a struct here must list its fields in exactly the
//! order and with exactly the types of its `.msg` definition. Every type
//! carries that list as `FIELDS` (written next to the field itself by the
//! `wire!` macro, so the two cannot drift), and `tests/msg_layout.rs`
//! checks it against the `.msg` / `.srv` files of this package and against
//! the standard definitions in [`definitions`].
//!
//! These are wire types only. Domain types (sensor readings, motor commands,
//! LUTs) live in the controller and simulation crates; nodes convert at the
//! edge.

pub mod cdr;
pub mod definitions;
pub mod topics;
pub mod type_hash;

use serde::{Deserialize, Serialize};

/// A wire type: its ROS 2 type name and its fields in wire order.
pub trait WireType: Serialize + serde::de::DeserializeOwned + Clone + std::fmt::Debug + Send + Sync + 'static {
    /// The ROS 2 type, `package/msg/Type` (or `package/srv/Type_Request` ...).
    const ROS_TYPE: &'static str;
    /// Fields in wire order, each with its ROS 2 type as written in the `.msg`.
    const FIELDS: &'static [(&'static str, &'static str)];
}

/// `("pkg", "Type")` of a ROS 2 type name `pkg/msg/Type` or `pkg/srv/Type`;
/// None for anything else.
pub fn package_and_name(ros_type: &str) -> Option<(&str, &str)> {
    let (pkg, rest) = ros_type.split_once('/')?;
    let name = rest.strip_prefix("msg/").or_else(|| rest.strip_prefix("srv/"))?;
    (!pkg.is_empty() && !name.is_empty() && !name.contains('/')).then_some((pkg, name))
}

/// A service of this package: its ROS 2 type and its request and response types.
pub trait Service {
    /// `kilobot_msgs/srv/Name`.
    const ROS_TYPE: &'static str;
    type Request: WireType;
    type Response: WireType;
}

macro_rules! service {
    ($(#[$m:meta])* $name:ident = $ros:literal ($req:ident, $resp:ident)) => {
        $(#[$m])*
        pub struct $name;
        impl Service for $name {
            const ROS_TYPE: &'static str = $ros;
            type Request = $req;
            type Response = $resp;
        }
    };
}

macro_rules! wire {
    ($(#[$m:meta])* $name:ident = $ros:literal { $($(#[$fm:meta])* $field:ident : $ty:ty = $rosty:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $($(#[$fm])* pub $field: $ty,)*
        }
        impl $name {
            /// The ROS 2 type, `package/msg/Type` (or `package/srv/Type_Request` ...).
            pub const ROS_TYPE: &'static str = $ros;
            /// Fields in wire order, each with its ROS 2 type as written in the `.msg`.
            pub const FIELDS: &'static [(&'static str, &'static str)] = &[$((stringify!($field), $rosty)),*];
        }
        impl WireType for $name {
            const ROS_TYPE: &'static str = $ros;
            const FIELDS: &'static [(&'static str, &'static str)] = &[$((stringify!($field), $rosty)),*];
        }
        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $name {}
    };
}

// ---- standard ROS 2 types (Jazzy layouts) ----

wire!(
    /// builtin_interfaces/msg/Time.
    Time = "builtin_interfaces/msg/Time" { sec: i32 = "int32", nanosec: u32 = "uint32" }
);
wire!(
    /// builtin_interfaces/msg/Duration.
    Duration = "builtin_interfaces/msg/Duration" { sec: i32 = "int32", nanosec: u32 = "uint32" }
);
wire!(
    /// rosgraph_msgs/msg/Clock: what /clock carries in ROS 2 (rclcpp, Gazebo, `ros2 bag play --clock`).
    Clock = "rosgraph_msgs/msg/Clock" { clock: Time = "builtin_interfaces/Time" }
);
wire!(
    /// std_msgs/msg/Header.
    Header = "std_msgs/msg/Header" { stamp: Time = "builtin_interfaces/Time", frame_id: String = "string" }
);
wire!(
    /// geometry_msgs/msg/Point.
    Point = "geometry_msgs/msg/Point" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64" }
);
wire!(
    /// geometry_msgs/msg/Vector3.
    Vector3 = "geometry_msgs/msg/Vector3" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64" }
);
wire!(
    /// geometry_msgs/msg/Quaternion.
    Quaternion = "geometry_msgs/msg/Quaternion" { x: f64 = "float64", y: f64 = "float64", z: f64 = "float64", w: f64 = "float64" }
);
wire!(
    /// geometry_msgs/msg/Pose.
    Pose = "geometry_msgs/msg/Pose" { position: Point = "Point", orientation: Quaternion = "Quaternion" }
);
wire!(
    /// geometry_msgs/msg/PoseArray: every robot's pose, on /kilobots/poses.
    PoseArray = "geometry_msgs/msg/PoseArray" { header: Header = "std_msgs/Header", poses: Vec<Pose> = "Pose[]" }
);
wire!(
    /// std_msgs/msg/ColorRGBA.
    ColorRGBA = "std_msgs/msg/ColorRGBA" { r: f32 = "float32", g: f32 = "float32", b: f32 = "float32", a: f32 = "float32" }
);
wire!(
    /// sensor_msgs/msg/CompressedImage (only as the empty texture of a Marker).
    CompressedImage = "sensor_msgs/msg/CompressedImage" { header: Header = "std_msgs/Header", format: String = "string", data: Vec<u8> = "uint8[]" }
);
wire!(
    /// visualization_msgs/msg/UVCoordinate.
    UVCoordinate = "visualization_msgs/msg/UVCoordinate" { u: f32 = "float32", v: f32 = "float32" }
);
wire!(
    /// visualization_msgs/msg/MeshFile.
    MeshFile = "visualization_msgs/msg/MeshFile" { filename: String = "string", data: Vec<u8> = "uint8[]" }
);
wire!(
    /// visualization_msgs/msg/Marker (Jazzy layout, with the texture and mesh-file fields).
    Marker = "visualization_msgs/msg/Marker" {
        header: Header = "std_msgs/Header",
        ns: String = "string",
        id: i32 = "int32",
        r#type: i32 = "int32",
        action: i32 = "int32",
        pose: Pose = "geometry_msgs/Pose",
        scale: Vector3 = "geometry_msgs/Vector3",
        color: ColorRGBA = "std_msgs/ColorRGBA",
        lifetime: Duration = "builtin_interfaces/Duration",
        frame_locked: bool = "bool",
        points: Vec<Point> = "geometry_msgs/Point[]",
        colors: Vec<ColorRGBA> = "std_msgs/ColorRGBA[]",
        texture_resource: String = "string",
        texture: CompressedImage = "sensor_msgs/CompressedImage",
        uv_coordinates: Vec<UVCoordinate> = "UVCoordinate[]",
        text: String = "string",
        mesh_resource: String = "string",
        mesh_file: MeshFile = "MeshFile",
        mesh_use_embedded_materials: bool = "bool",
    }
);
wire!(
    /// visualization_msgs/msg/MarkerArray: robots (coloured by cluster) and lights, on /kilobots/markers.
    MarkerArray = "visualization_msgs/msg/MarkerArray" { markers: Vec<Marker> = "Marker[]" }
);

impl Marker {
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_STRIP: i32 = 4;
    pub const ADD: i32 = 0;
    pub const DELETEALL: i32 = 3;
}

impl Time {
    /// Simulated time of `tick` with ticks of `tick_s` seconds.
    pub fn of_tick(tick: u64, tick_s: f64) -> Time {
        let ns = (tick as f64 * tick_s * 1e9).round() as u64;
        Time::of_nanos(ns)
    }

    /// The time `ns` nanoseconds after zero.
    pub fn of_nanos(ns: u64) -> Time {
        Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }

    /// Nanoseconds since zero (what a bag's log time is).
    pub fn nanos(&self) -> u64 {
        self.sec as u64 * 1_000_000_000 + self.nanosec as u64
    }
}

/// Nanoseconds of simulated time at `tick` with ticks of `tick_s` seconds:
/// the log time of everything recorded at that tick.
pub fn tick_ns(tick: u64, tick_s: f64) -> u64 {
    Time::of_tick(tick, tick_s).nanos()
}

// ---- kilobot_msgs ----

wire!(
    /// kilobot_msgs/msg/LightReading, on `/kilobot_<i>/light`.
    LightReading = "kilobot_msgs/msg/LightReading" { tick: u64 = "uint64", light: f64 = "float64" }
);
wire!(
    /// kilobot_msgs/msg/Neighbours, on `/kilobot_<i>/neighbours`.
    Neighbours = "kilobot_msgs/msg/Neighbours" { tick: u64 = "uint64", distances_mm: Vec<f64> = "float64[]" }
);
wire!(
    /// kilobot_msgs/msg/MotorCommand, on `/kilobot_<i>/motor_cmd`.
    MotorCommand = "kilobot_msgs/msg/MotorCommand" { tick: u64 = "uint64", left: f64 = "float64", right: f64 = "float64" }
);
wire!(
    /// kilobot_msgs/msg/SwarmReadings, on /kilobots/swarm_readings: every
    /// robot's readings of one tick (the swarm fast path).
    SwarmReadings = "kilobot_msgs/msg/SwarmReadings" {
        tick: u64 = "uint64",
        light: Vec<f64> = "float64[]",
        neighbour_counts: Vec<u32> = "uint32[]",
        distances_mm: Vec<f64> = "float64[]",
    }
);
wire!(
    /// kilobot_msgs/msg/SwarmCommands, on /kilobots/swarm_commands: one
    /// controller host's commands for one tick (the swarm fast path).
    SwarmCommands = "kilobot_msgs/msg/SwarmCommands" {
        tick: u64 = "uint64",
        robots: Vec<u32> = "uint32[]",
        left: Vec<f64> = "float64[]",
        right: Vec<f64> = "float64[]",
    }
);
wire!(
    /// kilobot_msgs/msg/GenerationStats, on /ga/generation.
    GenerationStats = "kilobot_msgs/msg/GenerationStats" {
        setting: String = "string",
        trial: u32 = "uint32",
        generation: u32 = "uint32",
        group_performance: f64 = "float64",
        best_fitness: f64 = "float64",
        mean_fitness: f64 = "float64",
        mean_left: f64 = "float64",
        mean_right: f64 = "float64",
        mean_light_distance_m: f64 = "float64",
        phototaxis_fraction: f64 = "float64",
        clusters: f64 = "float64",
        largest_cluster_fraction: f64 = "float64",
    }
);
wire!(
    /// kilobot_msgs/msg/Diagnostics, on /kilobots/diagnostics.
    Diagnostics = "kilobot_msgs/msg/Diagnostics" {
        tick: u64 = "uint64",
        dropped_topics: Vec<String> = "string[]",
        dropped_reasons: Vec<String> = "string[]",
        dropped_counts: Vec<u64> = "uint64[]",
    }
);
wire!(
    /// kilobot_msgs/msg/Worker, on /kilobots/workers: a simulator worker
    /// announcing its namespace and configuration once a second.
    Worker = "kilobot_msgs/msg/Worker" {
        namespace: String = "string",
        fingerprint: String = "string",
        robots: u32 = "uint32",
        evaluations: u64 = "uint64",
        busy: bool = "bool",
    }
);
wire!(
    /// kilobot_msgs/msg/Lights, on /kilobots/lights.
    Lights = "kilobot_msgs/msg/Lights" { tick: u64 = "uint64", positions: Vec<Point> = "geometry_msgs/Point[]", on: Vec<bool> = "bool[]" }
);
wire!(
    /// kilobot_msgs/msg/Population, on /ga/population.
    Population = "kilobot_msgs/msg/Population" {
        setting: String = "string",
        trial: u32 = "uint32",
        generation: u32 = "uint32",
        genome_len: u32 = "uint32",
        genes: Vec<f64> = "float64[]",
        fitness: Vec<f64> = "float64[]",
    }
);
wire!(
    /// kilobot_msgs/srv/SetLut request.
    SetLutRequest = "kilobot_msgs/srv/SetLut_Request" { genes: Vec<f64> = "float64[]" }
);
wire!(
    /// kilobot_msgs/srv/SetLut response.
    SetLutResponse = "kilobot_msgs/srv/SetLut_Response" { success: bool = "bool", message: String = "string" }
);
wire!(
    /// kilobot_msgs/srv/Reset request.
    ResetRequest = "kilobot_msgs/srv/Reset_Request" {
        trial_seed: u64 = "uint64",
        evaluation_index: u64 = "uint64",
        scenario: String = "string",
    }
);
wire!(
    /// kilobot_msgs/srv/Reset response.
    ResetResponse = "kilobot_msgs/srv/Reset_Response" { success: bool = "bool", message: String = "string" }
);
wire!(
    /// kilobot_msgs/srv/Evaluate request.
    EvaluateRequest = "kilobot_msgs/srv/Evaluate_Request" {
        trial_seed: u64 = "uint64",
        evaluation_index: u64 = "uint64",
        fingerprint: String = "string",
        call_id: u64 = "uint64",
    }
);
wire!(
    /// kilobot_msgs/srv/Evaluate response.
    EvaluateResponse = "kilobot_msgs/srv/Evaluate_Response" {
        success: bool = "bool",
        message: String = "string",
        fitness: Vec<f64> = "float64[]",
        mean_light_distance_m: f64 = "float64",
        phototaxis_fraction: f64 = "float64",
        clusters: u32 = "uint32",
        largest_cluster_fraction: f64 = "float64",
        silent_robots: Vec<u32> = "uint32[]",
        silent_since_tick: u64 = "uint64",
        dropped_topics: Vec<String> = "string[]",
        dropped_reasons: Vec<String> = "string[]",
        dropped_counts: Vec<u64> = "uint64[]",
    }
);

service!(
    /// kilobot_msgs/srv/SetLut: load a robot's LUT.
    SetLut = "kilobot_msgs/srv/SetLut" (SetLutRequest, SetLutResponse)
);
service!(
    /// kilobot_msgs/srv/Reset: place the robots anew.
    Reset = "kilobot_msgs/srv/Reset" (ResetRequest, ResetResponse)
);
service!(
    /// kilobot_msgs/srv/Evaluate: run one evaluation in lockstep.
    Evaluate = "kilobot_msgs/srv/Evaluate" (EvaluateRequest, EvaluateResponse)
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_split_into_package_and_name() {
        assert_eq!(package_and_name(LightReading::ROS_TYPE), Some(("kilobot_msgs", "LightReading")));
        assert_eq!(package_and_name(Evaluate::ROS_TYPE), Some(("kilobot_msgs", "Evaluate")));
        assert_eq!(package_and_name("kilobot_msgs/LightReading"), None);
        assert_eq!(package_and_name("/msg/X"), None);
    }

    #[test]
    fn tick_time_round_trips_through_nanoseconds() {
        let t = Time::of_tick(12_345, 0.1);
        assert_eq!((t.sec, t.nanosec), (1234, 500_000_000));
        assert_eq!(Time::of_nanos(t.nanos()), t);
        assert_eq!(tick_ns(3, 0.1), 300_000_000);
    }
}
