//! What ROS 2 tools see of a running graph, checked from another vendor's
//! DDS: a Cyclone DDS peer (PyPI `cyclonedds`, pinned in
//! tests/requirements.txt; the script is tests/ros_peer_cyclone.py) joins a simulator node and a
//! controller node in a network namespace of their own and reports what
//! `ros2 node list`, `ros2 topic info -v`, `ros2 param` and rqt_console
//! would show: our node names in `ros_discovery_info` (each writer under
//! its own node only), the participants' and publications' user data as
//! Jazzy's RMWs write it (`enclave=/;`, `typehash=RIHS01_...;` of a topic's
//! message type or a service's type), the simulator's parameters through the
//! `rcl_interfaces` services (read-only: a set is refused by name), the
//! simulator's services and parameters called in Fast DDS's layout and in
//! rmw_cyclonedds's (a header before each request and reply), and a
//! warning on `/rosout` when a peer sends a malformed request. And the
//! other way round: our GA calling a simulator and controllers that serve
//! in rmw_cyclonedds's layout.

mod graph;

use graph::{bin_dir, have_namespaces, in_namespace, one_graph_at_a_time};
use kilobot_msgs::topics::{RobotTopic, Topic};
use std::process::{Command, Stdio};

/// Whether Cyclone DDS's Python binding (tests/requirements.txt) is
/// installed; skips the test, saying how to install it, where not.
fn have_cyclonedds() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        graph::skip("needs python3 with cyclonedds: python3 -m pip install -r tests/requirements.txt");
    }
    ok
}

/// The nodes and DDS topics the peer waits for (and the test checks).
const NODES: &str = "/kilobot_sim,/kilobot_controllers_0,/kilobot_3/controller";
const TOPICS: &str = "rt/kilobot_3/light,rt/kilobots/swarm_commands,rt/kilobots/arena,rt/rosout,\
                      rr/kilobots/evaluateReply,rr/kilobot_sim/get_parametersReply";

/// Starts the simulator and a controller for robots 0-9 (`sim` and `ctl`
/// before their commands: environment variables; `ctl_flags` after), then
/// the Cyclone peer reading as `distro` does; the peer's JSON report.
fn what_a_cyclone_peer_sees(sim: &str, ctl: &str, ctl_flags: &str, distro: &str) -> serde_json::Value {
    let bin = bin_dir();
    let peer = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros_peer_cyclone.py");
    let script = format!(
        "{sim} {sim_bin} exp1a --setting N 2>/dev/null & S=$!; sleep 0.3; \
         {ctl} {ctl_bin} exp1a --setting N --robots 0-9 {ctl_flags} 2>/dev/null & C=$!; sleep 1; \
         timeout 90 python3 {peer} 60 {NODES} {TOPICS} {distro}; rc=$?; kill $S $C; exit $rc",
        sim_bin = bin.join("kilobot_sim_node").display(),
        ctl_bin = bin.join("kilobot_controller_node").display(),
    );
    let o = in_namespace(&script).stdout(Stdio::piped()).stderr(Stdio::piped()).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "the Cyclone peer failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

#[test]
fn a_cyclone_peer_sees_our_nodes_hashes_parameters_and_warnings() {
    if !have_namespaces() || !have_cyclonedds() {
        return;
    }
    let _one = one_graph_at_a_time();
    let seen = what_a_cyclone_peer_sees("", "", "", "jazzy");

    // Nodes, by the names ROS 2 tools list.
    let nodes: Vec<&str> = seen["nodes"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    for n in NODES.split(',') {
        assert!(nodes.contains(&n), "{n} is not in ros_discovery_info: {nodes:?}");
    }

    // Each writer under one node only (the participant's own
    // ros_discovery_info writer under none, as rmw_dds_common lists it).
    for participant in seen["node_writers"].as_array().unwrap() {
        let mut owner = std::collections::BTreeMap::new();
        for (node, gids) in participant.as_object().unwrap() {
            for g in gids.as_array().unwrap() {
                if let Some(other) = owner.insert(g.as_str().unwrap(), node.as_str()) {
                    panic!("writer {g} is listed under {other} and {node}");
                }
            }
        }
    }

    // User data as Jazzy's RMWs write it.
    let participants = seen["participant_user_data"].as_array().unwrap();
    assert!(participants.len() >= 2 && participants.iter().all(|u| u == "enclave=/;"), "{participants:?}");
    let publications = seen["publications"].as_object().unwrap();
    for topic in [Topic::Robot(3, RobotTopic::Light), Topic::SwarmCommands, Topic::Arena] {
        let dds = format!("rt{}", topic.name());
        let p = publications.get(&dds).unwrap_or_else(|| panic!("{dds} is not published: {:?}", publications.keys()));
        let hash = kilobot_msgs::type_hash::rihs01(topic.ros_type()).unwrap();
        assert_eq!(p["user_data"], format!("typehash={hash};"), "{dds}");
    }
    let log = kilobot_msgs::type_hash::rihs01(kilobot_msgs::definitions::ROSOUT_LOG).unwrap();
    assert_eq!(publications["rt/rosout"]["user_data"], format!("typehash={log};"));
    // A service's reply writer: the service type's hash.
    let get_parameters =
        kilobot_msgs::definitions::SERVICES.iter().map(|s| s.0).find(|s| s.ends_with("/GetParameters"));
    for (dds, srv) in [
        ("rr/kilobots/evaluateReply", <kilobot_msgs::Evaluate as kilobot_msgs::Service>::ROS_TYPE),
        ("rr/kilobot_sim/get_parametersReply", get_parameters.unwrap()),
    ] {
        let hash = kilobot_msgs::type_hash::rihs01_service(srv).unwrap();
        assert_eq!(publications[dds]["user_data"], format!("typehash={hash};"), "{dds}");
    }

    // Parameters, as `ros2 param list / get / set` ask for them.
    let listed: Vec<&str> =
        seen["list"].as_array().expect("list answered").iter().map(|n| n.as_str().unwrap()).collect();
    for p in ["experiment", "setting", "sim.robots.count", "sim.arena.size_m", "node.fingerprint"] {
        assert!(listed.contains(&p), "{p} not listed: {listed:?}");
    }
    let got = &seen["get"];
    assert_eq!(got["sim.robots.count"]["type"], 2, "an integer");
    assert_eq!(got["sim.robots.count"]["integer"], 50);
    assert_eq!(got["sim.arena.size_m"]["double"], 1.0);
    assert_eq!(got["experiment"]["string"], "exp1a");
    assert_eq!(got["no_such"]["type"], 0, "an unknown name is NOT_SET");
    let set = &seen["set"][0];
    assert_eq!(set["successful"], false);
    assert!(set["reason"].as_str().unwrap().contains("'sim.robots.count' is read-only"), "{set}");

    // The simulator's services in Fast DDS's layout.
    assert_eq!(seen["reset"]["success"], true, "{}", seen["reset"]);

    // The same services and parameters in rmw_cyclonedds's layout: each
    // reply in that layout, its header the request's.
    let cyclone = &seen["cyclone_layout"];
    for call in ["list", "get", "reset", "evaluate"] {
        assert_eq!(cyclone[call]["echoed"], true, "{call}: {cyclone}");
    }
    let listed = cyclone["list"]["names"].as_array().unwrap();
    assert!(listed.iter().any(|n| n == "sim.robots.count"), "{listed:?}");
    assert_eq!(cyclone["get"]["integer"], 50);
    assert_eq!(cyclone["reset"]["success"], true, "{cyclone}");
    let evaluate = &cyclone["evaluate"];
    assert_eq!(evaluate["success"], false, "another config's fingerprint is refused: {evaluate}");
    assert!(evaluate["message"].as_str().unwrap().contains("not-this-config"), "{evaluate}");

    // The malformed request, said on /rosout by the simulator.
    let rosout = seen["rosout"].as_array().unwrap();
    assert!(
        rosout.iter().any(|m| m["name"] == "kilobot_sim"
            && m["level"] == 30
            && m["msg"].as_str().unwrap().contains("malformed evaluate request")),
        "{rosout:?}"
    );
}

/// Under Humble (`ROS_DISTRO=humble`, as Humble's setup.bash sets it, or
/// `--ros-distro humble`, which wins over it) our nodes write
/// ros_discovery_info in Humble's layout: a peer reading it with Humble's
/// type (24-byte ids) lists every node, each id a GUID's 16 bytes and 8
/// zeros.
#[test]
fn humble_tools_list_our_nodes_when_ros_distro_is_humble() {
    if !have_namespaces() || !have_cyclonedds() {
        return;
    }
    let _one = one_graph_at_a_time();
    let seen = what_a_cyclone_peer_sees("ROS_DISTRO=humble", "ROS_DISTRO=jazzy", "--ros-distro humble", "humble");
    let nodes: Vec<&str> = seen["nodes"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    for n in NODES.split(',') {
        assert!(nodes.contains(&n), "{n} is not in Humble's ros_discovery_info: {nodes:?}");
    }
    let mut ids = 0;
    for participant in seen["node_writers"].as_array().unwrap() {
        for gids in participant.as_object().unwrap().values() {
            for g in gids.as_array().unwrap() {
                let g = g.as_str().unwrap();
                assert!(g.len() == 48 && g.ends_with(&"0".repeat(16)) && !g.starts_with(&"0".repeat(32)), "{g}");
                ids += 1;
            }
        }
    }
    assert!(ids > 0, "no writer ids: {seen}");
}

/// Our GA's clients call servers of rmw_cyclonedds's layout: `ga_node`
/// runs two generations against a Cyclone DDS peer that serves every
/// robot's `set_lut` and the simulator's services that way
/// (tests/ros_peer_cyclone_server.py), and what the peer answered is what
/// generations.csv says.
#[test]
fn the_ga_runs_against_a_simulator_and_controllers_on_rmw_cyclonedds() {
    if !have_namespaces() || !have_cyclonedds() {
        return;
    }
    let _one = one_graph_at_a_time();
    let out = tempfile::tempdir().unwrap();
    let peer = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros_peer_cyclone_server.py");
    let script = format!(
        "python3 {peer} 90 4 2 & P=$!; sleep 1; \
         timeout 90 {ga} exp1a --setting N --robots 4 --generations 2 --trials 1 --ticks 100 --record none -q -o {out}; \
         rc=$?; wait $P; p=$?; [ $rc = 0 ] && [ $p = 0 ]",
        ga = bin_dir().join("ga_node").display(),
        out = out.path().display(),
    );
    let o = in_namespace(&script).stdout(Stdio::piped()).stderr(Stdio::piped()).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "the GA or the peer failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    graph::assert_generations_are_the_peers_answers(out.path(), &stdout, 4);
}
