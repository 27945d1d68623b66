//! Every Rust wire type lists the same fields, in the same order, with the
//! same types as its ROS 2 definition: our `.msg` / `.srv` files in `msg/`,
//! and the standard definitions for the standard types. CDR is positional,
//! so a field out of order would garble every message silently.

use kilobot_msgs::definitions::{STANDARD, fields};
use kilobot_msgs::*;

fn ours(file: &str) -> String {
    std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn check(ros_type: &str, rust: &[(&str, &str)], text: &str) {
    let want = fields(text);
    let got: Vec<(String, String)> =
        rust.iter().map(|(n, t)| (n.trim_start_matches("r#").to_string(), t.to_string())).collect();
    assert_eq!(got, want, "{ros_type}: Rust fields differ from the definition");
}

fn srv(file: &str) -> (String, String) {
    let text = ours(file);
    let (req, resp) = text.split_once("---").expect("a .srv has a --- line");
    (req.to_string(), resp.to_string())
}

#[test]
fn kilobot_msgs_match_their_msg_and_srv_files() {
    check(LightReading::ROS_TYPE, LightReading::FIELDS, &ours("msg/LightReading.msg"));
    check(Neighbours::ROS_TYPE, Neighbours::FIELDS, &ours("msg/Neighbours.msg"));
    check(MotorCommand::ROS_TYPE, MotorCommand::FIELDS, &ours("msg/MotorCommand.msg"));
    check(SwarmReadings::ROS_TYPE, SwarmReadings::FIELDS, &ours("msg/SwarmReadings.msg"));
    check(SwarmCommands::ROS_TYPE, SwarmCommands::FIELDS, &ours("msg/SwarmCommands.msg"));
    check(GenerationStats::ROS_TYPE, GenerationStats::FIELDS, &ours("msg/GenerationStats.msg"));
    check(Diagnostics::ROS_TYPE, Diagnostics::FIELDS, &ours("msg/Diagnostics.msg"));
    check(Worker::ROS_TYPE, Worker::FIELDS, &ours("msg/Worker.msg"));
    check(Lights::ROS_TYPE, Lights::FIELDS, &ours("msg/Lights.msg"));
    check(Population::ROS_TYPE, Population::FIELDS, &ours("msg/Population.msg"));
    let (req, resp) = srv("srv/SetLut.srv");
    check(SetLutRequest::ROS_TYPE, SetLutRequest::FIELDS, &req);
    check(SetLutResponse::ROS_TYPE, SetLutResponse::FIELDS, &resp);
    let (req, resp) = srv("srv/Reset.srv");
    check(ResetRequest::ROS_TYPE, ResetRequest::FIELDS, &req);
    check(ResetResponse::ROS_TYPE, ResetResponse::FIELDS, &resp);
    let (req, resp) = srv("srv/Evaluate.srv");
    check(EvaluateRequest::ROS_TYPE, EvaluateRequest::FIELDS, &req);
    check(EvaluateResponse::ROS_TYPE, EvaluateResponse::FIELDS, &resp);
}

#[test]
fn standard_types_match_the_ros2_definitions() {
    let all: [(&str, &[(&str, &str)]); 16] = [
        (Time::ROS_TYPE, Time::FIELDS),
        (Duration::ROS_TYPE, Duration::FIELDS),
        (Clock::ROS_TYPE, Clock::FIELDS),
        (Header::ROS_TYPE, Header::FIELDS),
        (Point::ROS_TYPE, Point::FIELDS),
        (Vector3::ROS_TYPE, Vector3::FIELDS),
        (Quaternion::ROS_TYPE, Quaternion::FIELDS),
        (Pose::ROS_TYPE, Pose::FIELDS),
        (PoseArray::ROS_TYPE, PoseArray::FIELDS),
        (ColorRGBA::ROS_TYPE, ColorRGBA::FIELDS),
        (CompressedImage::ROS_TYPE, CompressedImage::FIELDS),
        (UVCoordinate::ROS_TYPE, UVCoordinate::FIELDS),
        (MeshFile::ROS_TYPE, MeshFile::FIELDS),
        (Marker::ROS_TYPE, Marker::FIELDS),
        (MarkerArray::ROS_TYPE, MarkerArray::FIELDS),
        (Time::ROS_TYPE, Time::FIELDS),
    ];
    for (ty, rust) in all {
        let (_, text) = STANDARD.iter().find(|(n, _)| *n == ty).unwrap_or_else(|| panic!("{ty} has no definition"));
        check(ty, rust, text);
    }
    assert_eq!(STANDARD.len(), 15, "every standard definition is checked");
}

#[test]
fn every_interface_file_is_listed_in_cmakelists_and_checked() {
    let cmake = ours("CMakeLists.txt");
    for dir in ["msg", "srv"] {
        for entry in std::fs::read_dir(format!("{}/{dir}", env!("CARGO_MANIFEST_DIR"))).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            assert!(cmake.contains(&format!("\"{dir}/{name}\"")), "{dir}/{name} is not in rosidl_generate_interfaces");
        }
    }
}

#[test]
fn sim_time_of_a_tick() {
    assert_eq!(Time::of_tick(0, 0.1), Time { sec: 0, nanosec: 0 });
    assert_eq!(Time::of_tick(25, 0.1), Time { sec: 2, nanosec: 500_000_000 });
    assert_eq!(Time::of_tick(50_000, 0.1), Time { sec: 5000, nanosec: 0 });
}

#[test]
fn schemas_carry_every_dependency_once() {
    use kilobot_msgs::definitions::ros2msg_schema;
    let s = ros2msg_schema("visualization_msgs/msg/MarkerArray").unwrap();
    // As rosbag2 writes them: each dependency named as its field refers to it.
    for dep in [
        "visualization_msgs/Marker",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "std_msgs/ColorRGBA",
        "builtin_interfaces/Duration",
        "sensor_msgs/CompressedImage",
        "visualization_msgs/UVCoordinate",
        "visualization_msgs/MeshFile",
    ] {
        assert_eq!(s.matches(&format!("\n\n{}\nMSG: {dep}\n", "=".repeat(80))).count(), 1, "{dep} in:\n{s}");
    }
    assert!(!s.contains("/msg/"), "no dependency named pkg/msg/Type:\n{s}");
    assert!(s.starts_with("Marker[] markers\n\n===="));
    let light = ros2msg_schema("kilobot_msgs/msg/LightReading").unwrap();
    assert!(!light.contains("MSG:"), "primitives need no dependencies");
    let clock = ros2msg_schema("rosgraph_msgs/msg/Clock").unwrap();
    assert_eq!(
        clock,
        format!(
            "builtin_interfaces/Time clock\n\n{}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            "=".repeat(80)
        )
    );
    // Depth first, sorted at each level: Pose's Point and Quaternion follow Pose at once.
    let poses = ros2msg_schema("geometry_msgs/msg/PoseArray").unwrap();
    let at = |name: &str| poses.find(&format!("MSG: {name}\n")).unwrap();
    assert!(at("geometry_msgs/Pose") < at("geometry_msgs/Point"));
    assert!(at("geometry_msgs/Quaternion") < at("std_msgs/Header"));
    assert!(at("std_msgs/Header") < at("builtin_interfaces/Time"));
}
