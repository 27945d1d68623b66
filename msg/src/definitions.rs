//! The `.msg` text of every type we publish, as ROS 2 Jazzy defines it
//! (comments and constants left out). Our own types are read from this
//! package's `msg/` and `srv/` folders; the standard ones are copied from
//! ros2/common_interfaces and rcl_interfaces. A recorder needs these texts
//! for MCAP schemas; `tests/msg_layout.rs` checks the Rust types against them.

/// (ROS type `pkg/msg/Type`, definition text).
pub const STANDARD: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    ("builtin_interfaces/msg/Duration", "int32 sec\nuint32 nanosec\n"),
    ("rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\n"),
    ("std_msgs/msg/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("geometry_msgs/msg/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/msg/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/msg/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/msg/Pose", "Point position\nQuaternion orientation\n"),
    ("geometry_msgs/msg/PoseArray", "std_msgs/Header header\nPose[] poses\n"),
    ("std_msgs/msg/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
    ("sensor_msgs/msg/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"),
    ("visualization_msgs/msg/UVCoordinate", "float32 u\nfloat32 v\n"),
    ("visualization_msgs/msg/MeshFile", "string filename\nuint8[] data\n"),
    (
        "visualization_msgs/msg/Marker",
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nUVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    ),
    ("visualization_msgs/msg/MarkerArray", "Marker[] markers\n"),
];

/// The type of `/rosout`.
pub const ROSOUT_LOG: &str = "rcl_interfaces/msg/Log";

/// Standard types our nodes publish for ROS 2 tools but never record
/// (`/rosout`): their hashes go into the DDS user data, as Jazzy's do.
pub const TOOLS: &[(&str, &str)] = &[(
    ROSOUT_LOG,
    "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\nbuiltin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\nstring function\nuint32 line\n",
)];

/// Our own definitions, from this package's `msg/` folder.
pub const OURS: &[(&str, &str)] = &[
    ("kilobot_msgs/msg/LightReading", include_str!("../msg/LightReading.msg")),
    ("kilobot_msgs/msg/Neighbours", include_str!("../msg/Neighbours.msg")),
    ("kilobot_msgs/msg/MotorCommand", include_str!("../msg/MotorCommand.msg")),
    ("kilobot_msgs/msg/SwarmReadings", include_str!("../msg/SwarmReadings.msg")),
    ("kilobot_msgs/msg/SwarmCommands", include_str!("../msg/SwarmCommands.msg")),
    ("kilobot_msgs/msg/GenerationStats", include_str!("../msg/GenerationStats.msg")),
    ("kilobot_msgs/msg/Diagnostics", include_str!("../msg/Diagnostics.msg")),
    ("kilobot_msgs/msg/Lights", include_str!("../msg/Lights.msg")),
    ("kilobot_msgs/msg/Population", include_str!("../msg/Population.msg")),
    ("kilobot_msgs/msg/Worker", include_str!("../msg/Worker.msg")),
];

/// The services we serve and call (ROS type `pkg/srv/Type`, the `.srv`
/// text: request, a line `---`, response): ours from this package's `srv/`
/// folder, the parameter services as rcl_interfaces defines them.
pub const SERVICES: &[(&str, &str)] = &[
    (<crate::Evaluate as crate::Service>::ROS_TYPE, include_str!("../srv/Evaluate.srv")),
    (<crate::Reset as crate::Service>::ROS_TYPE, include_str!("../srv/Reset.srv")),
    (<crate::SetLut as crate::Service>::ROS_TYPE, include_str!("../srv/SetLut.srv")),
    (
        "rcl_interfaces/srv/ListParameters",
        "uint64 DEPTH_RECURSIVE=0\nstring[] prefixes\nuint64 depth\n---\nListParametersResult result\n",
    ),
    ("rcl_interfaces/srv/GetParameters", "string[] names\n---\nParameterValue[] values\n"),
    ("rcl_interfaces/srv/SetParameters", "Parameter[] parameters\n---\nSetParametersResult[] results\n"),
    ("rcl_interfaces/srv/SetParametersAtomically", "Parameter[] parameters\n---\nSetParametersResult result\n"),
    ("rcl_interfaces/srv/DescribeParameters", "string[] names\n---\nParameterDescriptor[] descriptors\n"),
    ("rcl_interfaces/srv/GetParameterTypes", "string[] names\n---\nuint8[] types\n"),
];

/// The messages the parameter services refer to, as rcl_interfaces
/// defines them, and `service_msgs/msg/ServiceEventInfo`, which every
/// service's event message holds (its `char[16]` as rosidl reads `char`:
/// `uint8`).
pub const SERVICE_MESSAGES: &[(&str, &str)] = &[
    (
        "rcl_interfaces/msg/ParameterValue",
        "uint8 type\nbool bool_value\nint64 integer_value\nfloat64 double_value\nstring string_value\nbyte[] byte_array_value\nbool[] bool_array_value\nint64[] integer_array_value\nfloat64[] double_array_value\nstring[] string_array_value\n",
    ),
    ("rcl_interfaces/msg/Parameter", "string name\nParameterValue value\n"),
    (
        "rcl_interfaces/msg/ParameterDescriptor",
        "string name\nuint8 type\nstring description\nstring additional_constraints\nbool read_only false\nbool dynamic_typing false\nFloatingPointRange[<=1] floating_point_range\nIntegerRange[<=1] integer_range\n",
    ),
    ("rcl_interfaces/msg/FloatingPointRange", "float64 from_value\nfloat64 to_value\nfloat64 step\n"),
    ("rcl_interfaces/msg/IntegerRange", "int64 from_value\nint64 to_value\nuint64 step\n"),
    ("rcl_interfaces/msg/SetParametersResult", "bool successful\nstring reason\n"),
    ("rcl_interfaces/msg/ListParametersResult", "string[] names\nstring[] prefixes\n"),
    (
        "service_msgs/msg/ServiceEventInfo",
        "uint8 event_type\nbuiltin_interfaces/Time stamp\nuint8[16] client_gid\nint64 sequence_number\n",
    ),
];

/// The `.srv` text of `srv_type` (`pkg/srv/Type`) split into its request
/// and response definitions.
pub fn service_text(srv_type: &str) -> Option<(&'static str, &'static str)> {
    let text = SERVICES.iter().find(|(n, _)| *n == srv_type)?.1;
    let (request, response) = text.split_once("\n---")?;
    Some((request, response.strip_prefix('\n').unwrap_or(response)))
}

const PRIMITIVES: [&str; 17] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64",
    "uint64", "string", "wstring", "time", "duration",
];

/// The definition text of `ros_type` (`pkg/msg/Type`), ours or standard
/// (recorded, for tools, or held by a service's messages).
pub fn text(ros_type: &str) -> Option<&'static str> {
    OURS.iter().chain(STANDARD).chain(TOOLS).chain(SERVICE_MESSAGES).find(|(n, _)| *n == ros_type).map(|(_, t)| *t)
}

/// The type a field refers to, as rosbag2 names a dependency: as written
/// when it names its package (`std_msgs/Header`), else in the package of
/// the definition (`Point` in geometry_msgs: `geometry_msgs/Point`); None
/// for a primitive.
fn dependency(field_type: &str, pkg: &str) -> Option<String> {
    let base = field_type.split('[').next().unwrap_or(field_type);
    let base = base.split("<=").next().unwrap_or(base);
    if PRIMITIVES.contains(&base) {
        return None;
    }
    Some(if base.contains('/') { base.to_string() } else { format!("{pkg}/{base}") })
}

/// `pkg/msg/Type` of a dependency name (`pkg/Type` or `pkg/msg/Type`).
fn full_name(dep: &str) -> String {
    match dep.split('/').collect::<Vec<_>>()[..] {
        [pkg, ty] => format!("{pkg}/msg/{ty}"),
        _ => dep.to_string(),
    }
}

/// The `ros2msg` schema of `ros_type` exactly as rosbag2 writes it
/// (`LocalMessageDefinitionSource::get_full_text`): its own text, then,
/// depth first, each type it refers to that was not written yet, in sorted
/// order of the names as referenced, each after an empty line, a line of
/// 80 `=` and `MSG: pkg/Type`. None if a definition is missing.
pub fn ros2msg_schema(ros_type: &str) -> Option<String> {
    fn append(full: &str, seen: &mut std::collections::BTreeSet<String>, depth: u32) -> Option<String> {
        if depth == 0 {
            return None;
        }
        let text = text(full)?;
        let pkg = full.split('/').next().unwrap_or("");
        let deps: std::collections::BTreeSet<String> =
            fields(text).iter().filter_map(|(_, ty)| dependency(ty, pkg)).collect();
        let mut out = text.to_string();
        for dep in deps {
            if seen.insert(dep.clone()) {
                out.push('\n');
                out.push_str(&"=".repeat(80));
                out.push_str(&format!("\nMSG: {dep}\n"));
                out.push_str(&append(&full_name(&dep), seen, depth - 1)?);
            }
        }
        Some(out)
    }
    append(ros_type, &mut std::collections::BTreeSet::new(), 50)
}

/// The fields of a definition text: (name, type) per line, skipping
/// comments, blank lines and constants (`TYPE NAME=VALUE`); a default value
/// after the name (`float64 w 1`) is dropped.
pub fn fields(text: &str) -> Vec<(String, String)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter_map(|l| {
            let (ty, rest) = l.split_once(char::is_whitespace)?;
            // A constant's `=` follows its name (a bounded type's `<=` is in the type).
            if rest.contains('=') {
                return None;
            }
            let name = rest.split_whitespace().next()?;
            Some((name.to_string(), ty.to_string()))
        })
        .collect()
}
