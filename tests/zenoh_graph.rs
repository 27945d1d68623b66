//! The ROS 2 graph over Zenoh, as an rmw_zenoh user runs it: every
//! participant a Zenoh peer that reaches the others through a router on a
//! loopback port of the test's own (`--zenoh-connect`), the router served by
//! one of our processes (`--zenoh-router`). A whole run in one process, over
//! one simulator or two workers, and a graph of separate simulator,
//! controller and GA processes, give the
//! embedded run's generations.csv byte for byte; what cannot go with
//! Zenoh is refused by name. And a peer of rmw_zenoh's layout written apart
//! from our code (tests/ros_peer_zenoh.py, Zenoh's Python binding) lists
//! our graph and echoes /clock, drives two robots as our rule controller
//! does over DDS (the same bytes), serves the simulator's and
//! controllers' services to our GA, and puts malformed samples that our
//! nodes drop; a latched topic reaches late joiners both ways, as
//! rmw_zenoh latches one (zenoh-ext's publisher caches). Workers on two "hosts" (network namespaces joined by veth)
//! reach ga_node through a router on each host, as rmw_zenoh sets up
//! several hosts.

mod graph;

use graph::{Killed, bin_dir, free_endpoint, one_graph_at_a_time, run, small_run, wait_for_listener};
use std::io::{BufRead, Read};
use std::path::Path;
use std::process::{Command, Stdio};

/// exp1a's N setting over Zenoh at `endpoint`: a simulator of `robots`
/// robots (and `sim_flags`) that serves the router, and, once the router
/// listens, a controller node for every robot.
fn simulator_and_controllers(endpoint: &str, robots: &str, sim_flags: &[&str]) -> [Killed; 2] {
    let zenoh = ["--rmw", "zenoh", "--zenoh-connect", endpoint];
    let sim = Killed(
        Command::new(bin_dir().join("kilobot_sim_node"))
            .args(["exp1a", "--setting", "N", "--robots", robots])
            .args(sim_flags)
            .args(zenoh)
            .arg("--zenoh-router")
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_for_listener(endpoint);
    let ctl = Killed(
        Command::new(bin_dir().join("kilobot_controller_node"))
            .args(["exp1a", "--setting", "N", "--robot-count", robots])
            .args(zenoh)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    [sim, ctl]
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
fn a_whole_run_over_zenoh_gives_the_embedded_generations_csv_and_records_its_traffic_live() {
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
    // The bag is recorded from what crossed Zenoh, as over DDS, and holds
    // what the embedded run simulated.
    let read = |p: &Path| {
        let mut by = kilobot_bag::messages_by_topic(&p.join("bag")).unwrap();
        // The handshake may re-send the first tick's readings: identical repeats.
        by.values_mut().for_each(|v| v.dedup());
        by
    };
    let (e, z) = (read(&emb), read(&zenoh));
    for topic in ["/kilobot_0/light", "/kilobot_9/neighbours", "/kilobot_4/motor_cmd", "/kilobots/poses", "/clock"] {
        assert_eq!(e[topic].len(), 300, "{topic}: the final generation's 300 ticks");
        assert!(e[topic] == z[topic], "{topic}: what crossed Zenoh differs from what the embedded run simulated");
    }
    assert_eq!(z["/ga/generation"].len(), 3);
    assert_eq!(z["/kilobots/diagnostics"].len(), 3, "one per evaluation");
    assert_eq!(z["/kilobots/arena"].len(), 1, "the latched arena");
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
    let _graph = simulator_and_controllers(&endpoint, "10", &["--ticks", "300", "--seed", "7"]);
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

/// Clonal evaluation, 10 evaluations a generation and 60 in the run: work
/// to spread over workers.
const WORKER_RUN: &str =
    "exp1a --setting N --trials 2 --generations 3 --ticks 300 --robots 10 --evaluation clonal --seed 7";

/// Workers on two "hosts" (network namespaces joined by a veth pair with
/// link-local addresses, as the DDS multi-host test has them), set up as
/// rmw_zenoh documents it for several hosts: a router on each host, where
/// that host's nodes connect (`tcp/127.0.0.1:7447`), host B's router
/// connecting to host A's over the link (each router's configuration in
/// `ZENOH_ROUTER_CONFIG_URI`). ga_node serves host A's router, host B's
/// simulator serves B's; a worker (simulator and controllers, `--namespace
/// sim_<k>`) on each host. The run gives the embedded run's
/// generations.csv and bag, and each worker ran some of the evaluations.
#[test]
fn workers_on_two_hosts_reach_ga_node_through_their_zenoh_routers() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (emb, out) = (d.join("embedded"), d.join("ga"));
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(WORKER_RUN.split(' ')).args([
        "-q",
        "--out",
        emb.to_str().unwrap(),
    ]));
    let no_scouting = "scouting: { multicast: { enabled: false } }";
    let router_a = d.join("router_a.json5");
    std::fs::write(
        &router_a,
        format!(r#"{{ mode: "router", listen: {{ endpoints: ["tcp/127.0.0.1:7447", "tcp/169.254.77.1:7447"] }}, {no_scouting} }}"#),
    )
    .unwrap();
    let router_b = d.join("router_b.json5");
    std::fs::write(
        &router_b,
        format!(
            r#"{{ mode: "router", listen: {{ endpoints: ["tcp/127.0.0.1:7447"] }}, connect: {{ endpoints: ["tcp/169.254.77.1:7447"] }}, {no_scouting} }}"#
        ),
    )
    .unwrap();
    let hosts = graph::TwoHosts::new();
    let [a, b] = &hosts.names;
    let zenoh = "--rmw zenoh --zenoh-connect tcp/127.0.0.1:7447";
    let bin = |name: &str| bin_dir().join(name).display().to_string();
    // Waits (30 s at most) until host's router listens.
    let router_up = |host: &str| {
        format!(
            "t=0; until ip netns exec {host} ss -Hltn 'sport = :7447' | grep -q .; do sleep 0.05; t=$((t+1)); [ $t -gt 600 ] && exit 4; done; "
        )
    };
    let worker = |host: &str, ns: &str, serve: &str| {
        let ready = if serve.is_empty() { String::new() } else { router_up(host) };
        format!(
            "{serve} ip netns exec {host} {sim} {WORKER_RUN} --namespace {ns} {zenoh} {router} -q 2>{d}/{ns}.sim.err >/dev/null & NODES=\"$NODES $!\"; \
             {ready} ip netns exec {host} {ctl} exp1a --setting N --robot-count 10 --namespace {ns} {zenoh} 2>{d}/{ns}.ctl.err >/dev/null & NODES=\"$NODES $!\"; ",
            sim = bin("kilobot_sim_node"),
            ctl = bin("kilobot_controller_node"),
            router = if serve.is_empty() { "" } else { "--zenoh-router" },
            d = d.display(),
        )
    };
    let script = format!(
        "NODES=; ZENOH_ROUTER_CONFIG_URI={ra} ip netns exec {a} {ga} {WORKER_RUN} --workers --min-workers 2 {zenoh} --zenoh-router --out {out} > {d}/ga.log 2>&1 & GA=$!; \
         {up_a}{wa}{wb} wait $GA; status=$?; kill $NODES; wait; exit $status",
        ra = router_a.display(),
        ga = bin("ga_node"),
        out = out.display(),
        d = d.display(),
        up_a = router_up(a),
        wa = worker(a, "sim_0", ""),
        wb = worker(b, "sim_1", &format!("ZENOH_ROUTER_CONFIG_URI={}", router_b.display())),
    );
    let o = Command::new("sh").args(["-c", &script]).output().unwrap();
    let mut log = std::fs::read_to_string(d.join("ga.log")).unwrap_or_default();
    for ns in ["sim_0", "sim_1"] {
        for part in ["sim", "ctl"] {
            let err = std::fs::read_to_string(d.join(format!("{ns}.{part}.err"))).unwrap_or_default();
            log += &format!("--- {ns}.{part}.err:\n{err}");
        }
    }
    assert_ne!(o.status.code(), Some(4), "a router did not listen within 30 s:\n{log}");
    assert!(o.status.success(), "ga_node over two hosts and their Zenoh routers failed:\n{log}");
    let read = |dir: &Path, f: &str| std::fs::read(dir.join(f)).unwrap();
    assert_eq!(
        generations(&emb),
        generations(&out),
        "two Zenoh hosts: generations.csv differs from the embedded run's"
    );
    assert!(read(&emb, "bag/bag_0.mcap") == read(&out, "bag/bag_0.mcap"), "two Zenoh hosts: the bags differ");
    assert!(graph::done_by(&log, "/sim_1") > 0, "the other host's worker ran nothing:\n{log}");
    assert!(graph::done_by(&log, "/sim_0") > 0, "this host's worker ran nothing:\n{log}");
}

/// The rmw_zenoh peer: a Zenoh session of Zenoh's Python binding that
/// speaks rmw_zenoh's layout as its design documents it.
const PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros_peer_zenoh.py");

/// Whether python3 has Zenoh's Python binding; skips, saying how to
/// install it, where not.
fn have_python_zenoh() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import zenoh, zenoh.ext"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        graph::skip("needs python3 with eclipse-zenoh: python3 -m pip install -r tests/requirements.txt");
    }
    ok
}

/// Our GA's clients call servers of rmw_zenoh's layout: `ga_node` runs two
/// generations against a Zenoh peer that serves every robot's `set_lut`
/// and the simulator's services as rmw_zenoh does
/// (tests/ros_peer_zenoh.py), and what the peer answered is what
/// generations.csv says.
#[test]
fn the_ga_runs_against_a_simulator_and_controllers_on_rmw_zenoh() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = one_graph_at_a_time();
    let endpoint = free_endpoint();
    let hash = |t: &str| kilobot_msgs::type_hash::rihs01_service(t).unwrap();
    let hashes = format!(
        "SetLut={},Reset={},Evaluate={},Worker={}",
        hash(<kilobot_msgs::SetLut as kilobot_msgs::Service>::ROS_TYPE),
        hash(<kilobot_msgs::Reset as kilobot_msgs::Service>::ROS_TYPE),
        hash(<kilobot_msgs::Evaluate as kilobot_msgs::Service>::ROS_TYPE),
        kilobot_msgs::type_hash::rihs01(kilobot_msgs::Worker::ROS_TYPE).unwrap(),
    );
    // The configuration the GA runs, which a worker must announce.
    let overrides = kilobot_evolve::Overrides {
        sim: kilobot_evolve::SimOverrides { robots: Some(4), ticks: Some(100), ..Default::default() },
        ..Default::default()
    };
    let cfg = kilobot_evolve::ExperimentConfig::resolve("exp1a", &overrides).unwrap();
    let fingerprint = cfg.fingerprint(&"N".parse().unwrap());
    let peer = Command::new("python3")
        .args([PEER, "serve", &endpoint, "90", "4", "2", &fingerprint, &hashes])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut peer = Killed(peer);
    wait_for_listener(&endpoint);
    let out = tempfile::tempdir().unwrap();
    let mut ga = Command::new(bin_dir().join("ga_node"));
    ga.args(["exp1a", "--setting", "N", "--robots", "4", "--generations", "2", "--trials", "1", "--ticks", "100"])
        .args(["--rmw", "zenoh", "--zenoh-connect", &endpoint, "--record", "none", "-q", "-o"])
        .arg(out.path());
    run(ga);
    let (mut stdout, mut stderr) = (String::new(), String::new());
    peer.0.stdout.take().unwrap().read_to_string(&mut stdout).unwrap();
    peer.0.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    let status = peer.0.wait().unwrap();
    assert!(status.success(), "the Zenoh peer failed:\n{stdout}\n{stderr}");
    graph::assert_generations_are_the_peers_answers(out.path(), &stdout, 4);
}

/// A controller node of the user's own on rmw_zenoh drives two robots: an
/// rmw_zenoh peer subscribes to robots 3 and 7's readings and publishes
/// their motor commands with kilobot_rule_controller's rule, in lockstep,
/// and the run gives the bytes of the same run over DDS with
/// kilobot_rule_controller driving them.
#[test]
fn an_rmw_zenoh_peer_drives_two_robots_as_the_rule_controller_does_over_dds() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (dds, zenoh) = (dir.path().join("dds"), dir.path().join("zenoh"));
    let external = ["--transport", "ros2", "--external-robots", "3,7", "--record", "none"];
    // Over DDS, on a domain of this test's own.
    let domain = "90";
    let rule = Killed(
        Command::new(bin_dir().join("kilobot_rule_controller"))
            .args(["--robots", "3,7", "--robot-count", "10"])
            .env("ROS_DOMAIN_ID", domain)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    run(kilobots_evolve("1", &external).args(["--out", dds.to_str().unwrap()]).env("ROS_DOMAIN_ID", domain));
    drop(rule);
    // Over Zenoh, the peer listening where our participants connect.
    let endpoint = free_endpoint();
    let hash = |t: &str| kilobot_msgs::type_hash::rihs01(t).unwrap();
    let hashes = format!(
        "LightReading={},Neighbours={},MotorCommand={}",
        hash(kilobot_msgs::LightReading::ROS_TYPE),
        hash(kilobot_msgs::Neighbours::ROS_TYPE),
        hash(kilobot_msgs::MotorCommand::ROS_TYPE),
    );
    let mut peer = Killed(
        Command::new("python3")
            .args([PEER, "drive", &endpoint, "120", "3,7", &hashes])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    wait_for_listener(&endpoint);
    let o = kilobots_evolve("1", &external)
        .args(["--rmw", "zenoh", "--zenoh-connect", &endpoint, "--out", zenoh.to_str().unwrap()])
        .output()
        .unwrap();
    if !o.status.success() {
        let _ = peer.0.kill();
        let mut stderr = String::new();
        peer.0.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
        panic!("the run over Zenoh failed:\n{}\nthe peer:\n{stderr}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(generations(&dds), generations(&zenoh), "the rmw_zenoh peer drove robots 3 and 7 otherwise");
}

/// What `ros2 node list`, `ros2 topic list -t` and `ros2 topic echo /clock`
/// on rmw_zenoh see of our graph: an rmw_zenoh peer reads our liveliness
/// tokens (nodes, publishers with their types and RIHS01 hashes, servers)
/// and, subscribed on the publisher's key, gets /clock samples that decode
/// as CDR with rmw_zenoh's attachment, in order.
#[test]
fn an_rmw_zenoh_peer_lists_our_graph_and_echoes_clock() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = one_graph_at_a_time();
    let endpoint = free_endpoint();
    let zenoh = ["--rmw", "zenoh", "--zenoh-connect", endpoint.as_str()];
    let _graph = simulator_and_controllers(&endpoint, "4", &["--ticks", "100"]);
    let mut peer = Killed(
        Command::new("python3")
            .args([PEER, "watch", &endpoint, "60", "50"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut lines = std::io::BufReader::new(peer.0.stdout.take().unwrap()).lines();
    let ready = lines.next().expect("the peer says it is ready").unwrap();
    assert_eq!(ready, r#"{"ready": true}"#);
    // An evolution ticks the simulator, which publishes /clock to the reader.
    let out = tempfile::tempdir().unwrap();
    run(Command::new(bin_dir().join("ga_node"))
        .args(["exp1a", "--setting", "N", "--robots", "4", "--generations", "1", "--trials", "1", "--ticks", "100"])
        .args(zenoh)
        .args(["--record", "none", "-q", "-o"])
        .arg(out.path()));
    let seen = lines.next().map(|l| l.unwrap()).unwrap_or_default();
    let mut stderr = String::new();
    peer.0.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert!(peer.0.wait().unwrap().success(), "the Zenoh peer failed: {seen}\n{stderr}");
    let seen: serde_json::Value = serde_json::from_str(&seen).unwrap();

    let nodes: Vec<&str> = seen["nodes"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    for node in ["/kilobot_sim", "/kilobot_controllers_0"] {
        assert!(nodes.contains(&node), "{node} not in {nodes:?}");
    }
    // Each topic on its DDS type name and its type's RIHS01 hash.
    let typed = |ros_type: &str| {
        let (package, name) = kilobot_msgs::package_and_name(ros_type).unwrap();
        let dds = format!("{package}::msg::dds_::{name}_");
        serde_json::json!([dds, kilobot_msgs::type_hash::rihs01(ros_type).unwrap()])
    };
    assert_eq!(seen["publishers"]["/clock"], typed(kilobot_msgs::Clock::ROS_TYPE), "{seen}");
    assert_eq!(seen["publishers"]["/kilobot_0/light"], typed(kilobot_msgs::LightReading::ROS_TYPE), "{seen}");
    let evaluate = &seen["servers"]["/kilobots/evaluate"];
    let evaluate_type = <kilobot_msgs::Evaluate as kilobot_msgs::Service>::ROS_TYPE;
    assert_eq!(evaluate[1], kilobot_msgs::type_hash::rihs01_service(evaluate_type).unwrap(), "{seen}");
    // /clock: CDR times that go forward, one publisher's GID, its numbers rising.
    let clock = seen["clock"].as_array().unwrap();
    assert_eq!(clock.len(), 50);
    let ns = |c: &serde_json::Value| c["sec"].as_i64().unwrap() * 1_000_000_000 + c["nanosec"].as_i64().unwrap();
    for pair in clock.windows(2) {
        assert!(ns(&pair[1]) > ns(&pair[0]), "{pair:?}");
        assert!(pair[1]["seq"].as_i64() > pair[0]["seq"].as_i64(), "{pair:?}");
        assert_eq!(pair[1]["gid"], pair[0]["gid"]);
    }
}

/// The arena topic's type and its RIHS01 hash, as the latched-topic peer takes them.
fn arena_type_and_hash() -> [String; 2] {
    let ros_type = kilobot_msgs::MarkerArray::ROS_TYPE;
    [ros_type.to_string(), kilobot_msgs::type_hash::rihs01(ros_type).unwrap()]
}

/// The arena as the simulator of exp1a latches it, in CDR.
fn exp1a_arena() -> Vec<u8> {
    let cfg = kilobot_evolve::ExperimentConfig::resolve("exp1a", &Default::default()).unwrap();
    kilobot_msgs::cdr::encode(&kilobot_ros::traffic::arena(cfg.sim.arena.size_m)).unwrap()
}

/// The arena is latched over Zenoh as over DDS: an rmw_zenoh subscription
/// (transient local, made as rmw_zenoh makes one: zenoh-ext's advanced
/// subscriber querying the publishers' caches) that joins seconds after
/// the simulator published the arena once still gets it, with its
/// attachment.
#[test]
fn an_rmw_zenoh_subscription_that_joins_late_gets_the_latched_arena() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = one_graph_at_a_time();
    let endpoint = free_endpoint();
    let _sim = Killed(
        Command::new(bin_dir().join("kilobot_sim_node"))
            .args(["exp1a", "--setting", "N", "--robots", "4", "--rmw", "zenoh", "--zenoh-connect", &endpoint])
            .arg("--zenoh-router")
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_for_listener(&endpoint);
    // Late: the simulator publishes the arena as it starts, and never again.
    std::thread::sleep(std::time::Duration::from_secs(3));
    let [ros_type, hash] = arena_type_and_hash();
    let o = Command::new("python3")
        .args([PEER, "late", &endpoint, "20", "/kilobots/arena", &ros_type, &hash])
        .output()
        .unwrap();
    assert!(o.status.success(), "the late subscription got no arena: {}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(got["payload"].as_str().unwrap(), hex(&exp1a_arena()), "{got}");
    assert_eq!(got["seq"], 1, "{got}");
}

/// And the other way: a latched publisher on rmw_zenoh (an advanced
/// publisher with a cache, as rmw_zenoh makes a transient-local one) puts
/// an arena once; a subscription of ours with the arena's QoS (latched),
/// made afterwards, gets it.
#[test]
fn our_subscription_that_joins_late_gets_what_an_rmw_zenoh_peer_latched() {
    if !have_python_zenoh() {
        return;
    }
    let endpoint = free_endpoint();
    let [ros_type, hash] = arena_type_and_hash();
    let arena = exp1a_arena();
    let mut peer = Killed(
        Command::new("python3")
            .args([PEER, "latch", &endpoint, "60", "/kilobots/arena", &ros_type, &hash, &hex(&arena)])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut lines = std::io::BufReader::new(peer.0.stdout.take().unwrap()).lines();
    assert_eq!(lines.next().expect("the peer says it is ready").unwrap(), r#"{"ready": true}"#);
    std::thread::sleep(std::time::Duration::from_secs(1));
    let opts = kilobot_ros::net::ZenohOptions { connect: endpoint.clone(), serve_router: false };
    let ctx = kilobot_ros::rmw::Context::from(kilobot_ros::net::zenoh_context(&opts).unwrap());
    let mut node = ctx.node("/", "late_reader", false).unwrap();
    let sub = node.subscription::<kilobot_msgs::MarkerArray>("/kilobots/arena", &kilobot_ros::qos::latched()).unwrap();
    let start = std::time::Instant::now();
    let got = loop {
        if let Some((msg, _)) = sub.take().unwrap() {
            break msg;
        }
        assert!(start.elapsed() < std::time::Duration::from_secs(20), "no latched arena from the peer");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(kilobot_msgs::cdr::encode(&got).unwrap(), arena);
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A hostile peer on rmw_zenoh puts samples that are not CDR (with and
/// without rmw_zenoh's attachment) on robot 0's command and light keys
/// through a whole run over Zenoh: they are dropped, the simulator says so,
/// and the run gives the embedded run's generations.csv.
#[test]
fn malformed_samples_from_an_rmw_zenoh_peer_are_dropped_and_the_run_is_unchanged() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (emb, zenoh) = (dir.path().join("embedded"), dir.path().join("zenoh"));
    run(kilobots_evolve("1", &["--record", "none", "--out", emb.to_str().unwrap()]));
    let endpoint = free_endpoint();
    let hash = |t: &str| kilobot_msgs::type_hash::rihs01(t).unwrap();
    let hashes = format!(
        "LightReading={},MotorCommand={}",
        hash(kilobot_msgs::LightReading::ROS_TYPE),
        hash(kilobot_msgs::MotorCommand::ROS_TYPE),
    );
    let mut peer = Killed(
        Command::new("python3")
            .args([PEER, "hostile", &endpoint, "120", &hashes])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    wait_for_listener(&endpoint);
    let o = kilobots_evolve("1", &["--record", "none", "--transport", "ros2"])
        .args(["--rmw", "zenoh", "--zenoh-connect", &endpoint, "--out", zenoh.to_str().unwrap()])
        .output()
        .unwrap();
    let _ = peer.0.kill();
    let (mut sent, mut peer_err) = (String::new(), String::new());
    peer.0.stdout.take().unwrap().read_to_string(&mut sent).unwrap();
    peer.0.stderr.take().unwrap().read_to_string(&mut peer_err).unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "the run ended on a malformed sample: {err}\nthe peer:\n{peer_err}");
    assert!(sent.lines().count() >= 1, "fewer than 100 malformed samples went out:\n{peer_err}");
    assert!(err.contains("on /kilobot_0/motor_cmd (malformed sample)"), "the simulator did not say: {err}");
    assert_eq!(generations(&emb), generations(&zenoh), "malformed samples changed the results");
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
    // A router configuration that is not there is named, before anything runs.
    let missing = dir.path().join("missing_router.json5");
    let o = Command::new(bin_dir().join("kilobot_sim_node"))
        .args(["exp1a", "--setting", "N", "--rmw", "zenoh", "--zenoh-router", "--zenoh-connect", &free_endpoint()])
        .env("ZENOH_ROUTER_CONFIG_URI", &missing)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a simulator served a router it had no configuration for: {err}");
    assert!(err.contains(&format!("ZENOH_ROUTER_CONFIG_URI={}", missing.display())), "{err}");
}
