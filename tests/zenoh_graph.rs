//! The ROS 2 graph over Zenoh, as an rmw_zenoh user runs it: every
//! participant a Zenoh peer that reaches the others through a router on a
//! loopback port of the test's own (`--zenoh-connect`), the router served by
//! one of our processes (`--zenoh-router`). A whole run in one process, over
//! one simulator or two workers, and a graph of separate simulator,
//! controller and GA processes, give the
//! embedded run's generations.csv byte for byte; what cannot go with
//! Zenoh is refused by name.

mod graph;

use graph::{Killed, bin_dir, one_graph_at_a_time, run, small_run};
use std::path::Path;
use std::process::{Command, Stdio};

/// Waits (up to 30 s) until something listens on the TCP `endpoint`
/// (`tcp/127.0.0.1:PORT`): the router, before its peers start.
fn wait_for_listener(endpoint: &str) {
    let addr = endpoint.trim_start_matches("tcp/");
    let start = std::time::Instant::now();
    while std::net::TcpStream::connect(addr).is_err() {
        assert!(start.elapsed() < std::time::Duration::from_secs(30), "nothing listens on {endpoint}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A loopback TCP endpoint that no one listens on now.
fn free_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    format!("tcp/127.0.0.1:{port}")
}

fn kilobots_evolve(trials: &'static str, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kilobots"));
    c.arg("evolve").args(small_run(trials)).arg("-q").args(extra);
    c
}

fn generations(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("generations.csv")).unwrap()
}

#[test]
fn a_whole_run_over_zenoh_gives_the_embedded_generations_csv() {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (emb, zenoh) = (dir.path().join("embedded"), dir.path().join("zenoh"));
    run(kilobots_evolve("1", &["--out", emb.to_str().unwrap()]));
    let endpoint = free_endpoint();
    run(kilobots_evolve(
        "1",
        &[
            "--transport",
            "ros2",
            "--rmw",
            "zenoh",
            "--zenoh-router",
            "--zenoh-connect",
            &endpoint,
            "--out",
            zenoh.to_str().unwrap(),
        ],
    ));
    assert_eq!(generations(&emb), generations(&zenoh), "embedded and --rmw zenoh differ");
    assert_eq!(String::from_utf8_lossy(&generations(&zenoh)).lines().count(), 4);
    // The bag is written from the evaluations' seeds, as the embedded run's.
    let bag = |d: &Path| std::fs::read(d.join("bag/bag_0.mcap")).unwrap();
    assert!(bag(&emb) == bag(&zenoh), "the bags differ");
}

#[test]
fn evaluations_dispatched_over_two_zenoh_workers_give_the_embedded_generations_csv() {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (emb, workers) = (dir.path().join("embedded"), dir.path().join("workers"));
    run(kilobots_evolve("2", &["--record", "none", "--out", emb.to_str().unwrap()]));
    let endpoint = free_endpoint();
    let zenoh = ["--rmw", "zenoh", "--zenoh-router", "--zenoh-connect", &endpoint];
    run(kilobots_evolve("2", &["--record", "none", "--transport", "ros2", "--simulators", "2"])
        .args(zenoh)
        .args(["--out", workers.to_str().unwrap()]));
    assert_eq!(generations(&emb), generations(&workers), "embedded and two Zenoh workers differ");
    assert_eq!(String::from_utf8_lossy(&generations(&workers)).lines().count(), 7);
}

#[test]
fn separate_simulator_controller_and_ga_processes_over_a_zenoh_router_give_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    let endpoint = free_endpoint();
    let zenoh = ["--rmw", "zenoh", "--zenoh-connect", endpoint.as_str()];
    // The simulator serves the router; the others connect to it.
    let _sim = Killed(
        Command::new(bin_dir().join("kilobot_sim_node"))
            .args(["exp1a", "--setting", "N", "--robots", "10", "--ticks", "300", "--seed", "7"])
            .args(zenoh)
            .arg("--zenoh-router")
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_for_listener(&endpoint);
    let _ctl = Killed(
        Command::new(bin_dir().join("kilobot_controller_node"))
            .args(["exp1a", "--setting", "N", "--robot-count", "10"])
            .args(zenoh)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let dir = tempfile::tempdir().unwrap();
    let (emb, ga) = (dir.path().join("embedded"), dir.path().join("ga"));
    run(kilobots_evolve("1", &["--record", "none", "--out", emb.to_str().unwrap()]));
    run(Command::new(bin_dir().join("ga_node")).args(small_run("1")).args(zenoh).args([
        "-q",
        "--record",
        "none",
        "--out",
        ga.to_str().unwrap(),
    ]));
    assert_eq!(generations(&emb), generations(&ga), "embedded and ga_node over Zenoh differ");
}

#[test]
fn flags_that_do_not_go_with_zenoh_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["evolve"])
        .args(small_run("1"))
        .args(["--transport", "ros2", "--out", &out("bogus")])
        .env("RMW_IMPLEMENTATION", "rmw_bogus_cpp")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("RMW_IMPLEMENTATION=rmw_bogus_cpp"), "{err}");
    // A bag is published over DDS only.
    run(kilobots_evolve("1", &["--out", &out("run")]));
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["replay", &format!("{}/bag/bag_0.mcap", out("run")), "--publish", "--rmw", "zenoh"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--rmw") && err.contains("over DDS only"), "{err}");
    // DDS Security has no Zenoh counterpart here.
    let keystore = dir.path().join("keystore");
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["evolve"])
        .args(small_run("1"))
        .args([
            "--transport",
            "ros2",
            "--rmw",
            "zenoh",
            "--secure",
            keystore.to_str().unwrap(),
            "--out",
            &out("secure"),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--secure") && err.contains("Zenoh"), "{err}");
}
