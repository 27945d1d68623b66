//! The ROS 2 graph as users run it, on loopback DDS, each test on a DDS
//! domain of its own (two graphs on one domain would hear each other) and
//! one graph at a time (see `one_graph_at_a_time`): the same evolution
//! through three transports gives byte-identical results; two robots driven
//! by an external, non-LUT controller process; and every topic of the graph
//! carries messages, seen from a separate process (this test's); and a
//! killed ga_node resumes over the running graph; and a hostile peer's
//! malformed samples are dropped without changing a result.

use kilobot_msgs as wire;
use kilobot_msgs::WireType;
use ros2_client::dds::Subscription;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};
mod graph;

use graph::{Killed, bin_dir, one_graph_at_a_time, run};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The small config of the ROS 2 issue: 10 robots, 300 ticks, 3 generations, seed 7.
const SMALL: [&str; 11] =
    ["exp1a", "--setting", "N", "--trials", "1", "--generations", "3", "--ticks", "300", "--robots", "10"];

fn kilobots(domain: u16, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kilobots"));
    c.arg("evolve").args(SMALL).args(["--seed", "7", "-q"]).args(extra).env("ROS_DOMAIN_ID", domain.to_string());
    c
}

const DOMAIN_TRANSPORTS: u16 = 71;
const DOMAIN_EXTERNAL: u16 = 72;
const DOMAIN_TOPICS: u16 = 73;
const DOMAIN_CLONAL: u16 = 74;
const DOMAIN_REALTIME: u16 = 75;
const DOMAIN_EXTERNAL_DRIVEN: u16 = 76;

#[test]
fn three_transports_give_byte_identical_generations_csv() {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let (emb, ros, sh) = (dir.path().join("embedded"), dir.path().join("ros2"), dir.path().join("shell"));
    run(kilobots(DOMAIN_TRANSPORTS, &["--out", emb.to_str().unwrap()]).arg("--jobs").arg("2"));
    run(kilobots(DOMAIN_TRANSPORTS, &["--transport", "ros2", "--out", ros.to_str().unwrap()]));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/evolve.sh");
    let o = run(Command::new("bash")
        .arg(script)
        .args(SMALL)
        .args(["--seed", "7", "-q", "--out", sh.to_str().unwrap()])
        .env("KILOBOTS_BIN", bin_dir())
        .env("ROS_DOMAIN_ID", DOMAIN_TRANSPORTS.to_string()));
    let read = |p: &Path| std::fs::read(p.join("generations.csv")).unwrap();
    assert_eq!(read(&emb), read(&ros), "embedded and --transport ros2 differ");
    assert_eq!(read(&emb), read(&sh), "embedded and launch_scripts/evolve.sh differ");
    assert_eq!(String::from_utf8_lossy(&read(&emb)).lines().count(), 4);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("lost"), "lockstep lost ticks: {stderr}");
    // evolve.sh stopped every node it started.
    let ps = Command::new("pgrep").args(["-f", &format!("{}/kilobot_sim_node", bin_dir().display())]).output().unwrap();
    assert!(ps.stdout.is_empty(), "a simulator node outlived evolve.sh");
}

#[test]
fn an_external_controller_drives_two_robots_in_lockstep() {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let _rule = Killed(
        Command::new(bin_dir().join("kilobot_rule_controller"))
            .args(["--robots", "3,7", "--robot-count", "10"])
            .env("ROS_DOMAIN_ID", DOMAIN_EXTERNAL.to_string())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let outs: Vec<PathBuf> = (0..2).map(|k| dir.path().join(format!("ext{k}"))).collect();
    for out in &outs {
        let o = run(kilobots(
            DOMAIN_EXTERNAL,
            &["--transport", "ros2", "--external-robots", "3,7", "--out", out.to_str().unwrap()],
        ));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("lost"), "the external robots missed ticks: {stderr}");
    }
    let read = |p: &Path| std::fs::read_to_string(p.join("generations.csv")).unwrap();
    assert_eq!(read(&outs[0]), read(&outs[1]), "an external controller in lockstep is deterministic too");
    let lut_only = dir.path().join("lut");
    run(kilobots(DOMAIN_EXTERNAL, &["--out", lut_only.to_str().unwrap()]));
    assert_ne!(read(&outs[0]), read(&lut_only), "robots 3 and 7 ran the rule, not a LUT");
}

/// Robots declared external to ga_node while our own LUT controller still
/// serves them (its node started without `--except`): the GA refuses,
/// naming them, instead of scoring LUTs it never loaded.
#[test]
fn the_ga_refuses_external_robots_that_a_lut_controller_still_drives() {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let domain = DOMAIN_EXTERNAL_DRIVEN.to_string();
    let node = |bin: &str, extra: &[&str]| {
        Killed(
            Command::new(bin_dir().join(bin))
                .args(["exp1a", "--setting", "N"])
                .args(extra)
                .env("ROS_DOMAIN_ID", &domain)
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let _sim = node("kilobot_sim_node", &["--ticks", "300", "--robots", "10"]);
    let _controllers = node("kilobot_controller_node", &["--robot-count", "10"]);
    let out = dir.path().join("ga");
    let o = Command::new(bin_dir().join("ga_node"))
        .args(SMALL)
        .args(["--seed", "7", "-q", "--external-robots", "3,7", "--out", out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", &domain)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the GA ran robots 3 and 7 on LUTs it never loaded: {stderr}");
    assert!(stderr.contains("robots 3,7 are external (--external-robots), yet a LUT controller serves"), "{stderr}");
}

/// Reliable, deep enough to lose nothing; transient local only for the
/// latched arena (a transient-local reader does not match a volatile writer).
fn qos(latched: bool) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(if latched { Durability::TransientLocal } else { Durability::Volatile })
        .history(History::KeepLast { depth: 1000 })
}

/// A subscription that counts what it receives.
struct Counter {
    name: &'static str,
    take: Box<dyn FnMut() -> usize>,
    count: usize,
}

/// The DDS type name of a wire type (its ROS_TYPE, checked against the
/// `.msg` files by kilobot_msgs' layout test).
fn type_name<T: WireType>() -> MessageTypeName {
    let (pkg, ty) = kilobot_msgs::package_and_name(T::ROS_TYPE).unwrap();
    MessageTypeName::new(pkg, ty)
}

fn counter<T: WireType>(node: &mut ros2_client::dds::Node, ns: &str, name: &'static str) -> Counter {
    let q = qos(name == "arena");
    let t = node.create_topic(&Name::new(ns, name).unwrap(), type_name::<T>(), &q).unwrap();
    let sub: Subscription<T> = node.create_subscription(&t, None).unwrap();
    Counter {
        name,
        take: Box::new(move || {
            let mut n = 0;
            while let Ok(Some(_)) = sub.take() {
                n += 1;
            }
            n
        }),
        count: 0,
    }
}

/// A probe in another process subscribes to every topic, as `ros2 topic
/// echo` would. Each robot's own readings are published because the probe
/// reads them (nobody reading them costs nothing); on the default swarm
/// path our controllers answer in bulk, so a robot's own motor_cmd stays
/// silent and /kilobots/swarm_commands carries its commands.
#[test]
fn every_topic_carries_messages_seen_from_another_process() {
    let _serial = one_graph_at_a_time();
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN_TOPICS).unwrap();
    let mut node =
        ctx.new_node(NodeName::new("/", "topic_probe").unwrap(), NodeOptions::new().enable_rosout(false)).unwrap();
    let mut counters = vec![
        counter::<wire::Clock>(&mut node, "/", "clock"),
        counter::<wire::PoseArray>(&mut node, "/kilobots", "poses"),
        counter::<wire::MarkerArray>(&mut node, "/kilobots", "markers"),
        counter::<wire::MarkerArray>(&mut node, "/kilobots", "arena"),
        counter::<wire::Lights>(&mut node, "/kilobots", "lights"),
        counter::<wire::Diagnostics>(&mut node, "/kilobots", "diagnostics"),
        counter::<wire::GenerationStats>(&mut node, "/ga", "generation"),
        counter::<wire::LightReading>(&mut node, "/kilobot_0", "light"),
        counter::<wire::Neighbours>(&mut node, "/kilobot_9", "neighbours"),
        counter::<wire::MotorCommand>(&mut node, "/kilobot_5", "motor_cmd"),
        counter::<wire::SwarmReadings>(&mut node, "/kilobots", "swarm_readings"),
        counter::<wire::SwarmCommands>(&mut node, "/kilobots", "swarm_commands"),
        counter::<wire::Diagnostics>(&mut node, "/kilobots", "heartbeat"),
    ];
    let dir = tempfile::tempdir().unwrap();
    // Longer evaluations, so that the probe has matched well before the end.
    let mut graph = Killed(
        Command::new(env!("CARGO_BIN_EXE_kilobots"))
            .arg("evolve")
            .args([
                "exp1a",
                "--setting",
                "N",
                "--trials",
                "1",
                "--generations",
                "3",
                "--ticks",
                "1500",
                "--robots",
                "10",
                "-q",
            ])
            .args(["--transport", "ros2", "--out", dir.path().join("run").to_str().unwrap()])
            .env("ROS_DOMAIN_ID", DOMAIN_TOPICS.to_string())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        for c in &mut counters {
            c.count += (c.take)();
        }
        let done = graph.0.try_wait().unwrap().is_some();
        if done || Instant::now() > deadline {
            std::thread::sleep(Duration::from_millis(300));
            for c in &mut counters {
                c.count += (c.take)();
            }
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let report: Vec<(&str, usize)> = counters.iter().map(|c| (c.name, c.count)).collect();
    eprintln!("messages seen: {report:?}");
    for (name, count) in report {
        match name {
            "motor_cmd" => assert_eq!(count, 0, "the swarm path answered on a robot's own topic"),
            _ => assert!(count > 0, "no message on {name}"),
        }
    }
}

/// Runs a small exp1a NDM evolution with `extra` flags embedded and over
/// the graph, and asserts that both wrote the same generations.csv.
fn graph_matches_embedded(extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let args = ["exp1a", "--setting", "NDM", "--trials", "1", "--generations", "3", "--ticks", "100", "--robots", "6"];
    let (emb, ros) = (dir.path().join("emb"), dir.path().join("ros"));
    let go = |out: &Path, transport: &str| {
        run(Command::new(env!("CARGO_BIN_EXE_kilobots"))
            .arg("evolve")
            .args(args)
            .args(["--seed", "3", "-q"])
            .args(extra)
            .args(["--transport", transport, "--out", out.to_str().unwrap()])
            .env("ROS_DOMAIN_ID", DOMAIN_CLONAL.to_string()));
    };
    go(&emb, "embedded");
    go(&ros, "ros2");
    let read = |p: &Path| std::fs::read(p.join("generations.csv")).unwrap();
    assert_eq!(read(&emb), read(&ros), "embedded and ros2 differ with {extra:?}");
}

#[test]
fn clonal_evaluation_over_the_graph_matches_the_embedded_run() {
    let _serial = one_graph_at_a_time();
    // Clonal evaluation loads the same LUT on every robot before each
    // evaluation; with one evaluation per generation every individual's
    // request names the same seed, so none may be answered from the cache
    // of another's (the simulator caches only a resend of the same call).
    graph_matches_embedded(&["--evaluation", "clonal", "--evaluations-per-generation", "1"]);
}

#[test]
fn cma_es_and_the_es_over_the_graph_match_the_embedded_run() {
    let _serial = one_graph_at_a_time();
    // The GA node is the optimiser node: whichever optimiser breeds, the
    // graph only evaluates what it asks.
    graph_matches_embedded(&["--optimizer", "cmaes", "--evaluation", "clonal"]);
    graph_matches_embedded(&["--optimizer", "es"]);
}

#[test]
fn kilobot_motion_over_the_graph_matches_the_embedded_run_on_both_backends() {
    let _serial = one_graph_at_a_time();
    // The motion model is the simulator's: each motor on or off
    // (MODEL.md §10), the same whether the LUTs cross DDS or not.
    graph_matches_embedded(&["--motion", "kilobot"]);
    graph_matches_embedded(&["--motion", "kilobot", "--physics", "rapier2d"]);
}

#[test]
fn realtime_mode_free_runs_and_reset_moves_the_light() {
    let _serial = one_graph_at_a_time();
    let node = |bin: &str, extra: &[&str]| {
        Killed(
            Command::new(bin_dir().join(bin))
                .args(["exp1a", "--setting", "N", "--robots", "4"])
                .args(extra)
                .env("ROS_DOMAIN_ID", DOMAIN_REALTIME.to_string())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let _sim = node("kilobot_sim_node", &["--realtime", "--ticks", "100000"]);
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN_REALTIME).unwrap();
    let mut probe =
        ctx.new_node(NodeName::new("/", "realtime_probe").unwrap(), NodeOptions::new().enable_rosout(false)).unwrap();
    let t = probe
        .create_topic(&Name::new("/kilobots", "lights").unwrap(), type_name::<wire::Lights>(), &qos(false))
        .unwrap();
    let lights: Subscription<wire::Lights> = probe.create_subscription(&t, None).unwrap();
    let client = kilobot_ros::client::GraphClient::new(&ctx, &[]).unwrap();
    // No controller runs: in real time the robots simply stand still, and ticks go on.
    client.reset(5, 0, "kind: centre\nlight: [0.3, -0.2]\n").unwrap();
    let start = Instant::now();
    let (mut ticks, mut moved, mut last_tick) = (0, false, None);
    while start.elapsed() < Duration::from_secs(3) {
        while let Ok(Some((m, _))) = lights.take() {
            ticks += 1;
            moved |= m.positions.first().is_some_and(|p| (p.x - 0.3).abs() < 1e-9 && (p.y + 0.2).abs() < 1e-9);
            last_tick = Some(m.tick);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(moved, "after the reset the light is at (0.3, -0.2); {ticks} messages, last tick {last_tick:?}");
    // Wall-clock pacing, loosely: 3 s at 10 ticks per second, not thousands.
    assert!((5..=60).contains(&ticks), "{ticks} ticks seen in 3 s (last {last_tick:?})");
    let bad = client.reset(5, 0, "kind: centre\nlight: [3.0, 0.0]\n").unwrap_err();
    assert!(bad.to_string().contains("inside the arena"), "{bad}");
}

/// In lockstep (the mode the GA uses), a Reset that carries a scenario
/// changes what the next evaluations sense, and a Reset whose scenario does
/// not parse or does not fit is refused with the field named.
#[test]
fn a_reset_with_a_scenario_changes_the_next_lockstep_evaluation() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 85;
    let node = |bin: &str, extra: &[&str]| {
        Killed(
            Command::new(bin_dir().join(bin))
                .args(["exp1a", "--setting", "N"])
                .args(extra)
                .env("ROS_DOMAIN_ID", DOMAIN.to_string())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let _sim = node("kilobot_sim_node", &["--robots", "4", "--ticks", "60"]);
    let _ctl = node("kilobot_controller_node", &["--robot-count", "4"]);
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN).unwrap();
    let robots = [0, 1, 2, 3];
    let mut client = kilobot_ros::client::GraphClient::new(&ctx, &robots).unwrap();
    let lut = kilobot_evolve::lutfile::hand_made_phototaxis();
    let luts: Vec<(usize, &[f64])> = robots.iter().map(|&i| (i, lut.as_slice())).collect();
    client.set_luts(&luts, false).unwrap();
    let evaluate = |client: &mut kilobot_ros::client::GraphClient| {
        let r = client.evaluate(5, 0, "").unwrap();
        assert!(r.success, "evaluate failed: {}", r.message);
        r
    };
    let centre = evaluate(&mut client);
    client.reset(5, 0, "kind: centre\nlight: [0.4, 0.4]\n").unwrap();
    let corner = evaluate(&mut client);
    // The same seed places the robots alike; only the light moved, so the
    // readings, and with them the fitness and the distance to the light, differ.
    assert_ne!(centre.fitness, corner.fitness, "the scenario of the reset did not reach the readings");
    assert!(
        (centre.mean_light_distance_m - corner.mean_light_distance_m).abs() > 0.05,
        "mean distance to the light {} at the centre, {} at (0.4, 0.4)",
        centre.mean_light_distance_m,
        corner.mean_light_distance_m
    );
    let again = evaluate(&mut client);
    assert_eq!(corner.fitness, again.fitness, "the scenario holds for every later evaluation");
    client.reset(5, 0, "kind: centre\nlight: [0.0, 0.0]\n").unwrap();
    assert_eq!(evaluate(&mut client).fitness, centre.fitness, "back at the centre, the first evaluation again");
    let unknown = client.reset(5, 0, "kind: centre\nlite: [0.1, 0.1]\n").unwrap_err().to_string();
    assert!(unknown.contains("scenario") && unknown.contains("lite"), "{unknown}");
    let outside = client.reset(5, 0, "kind: centre\nlight: [3.0, 0.0]\n").unwrap_err().to_string();
    assert!(outside.contains("scenario.light") || outside.contains("inside the arena"), "{outside}");
}

#[test]
fn the_graph_records_what_crossed_dds_and_it_is_what_the_embedded_run_records() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 76;
    let dir = tempfile::tempdir().unwrap();
    let (emb, ros) = (dir.path().join("emb"), dir.path().join("ros"));
    run(kilobots(DOMAIN, &["--out", emb.to_str().unwrap()]));
    run(kilobots(DOMAIN, &["--transport", "ros2", "--out", ros.to_str().unwrap()]));
    let read = |p: &Path| {
        let mut by = kilobot_bag::messages_by_topic(&p.join("bag")).unwrap();
        // The handshake may re-send the first tick's readings: identical repeats.
        by.values_mut().for_each(|v| v.dedup());
        by
    };
    let (e, r) = (read(&emb), read(&ros));
    for topic in [
        "/kilobot_0/light",
        "/kilobot_9/neighbours",
        "/kilobot_4/motor_cmd",
        "/kilobots/poses",
        "/kilobots/lights",
        "/clock",
    ] {
        assert_eq!(e[topic].len(), 300, "{topic}: the final generation's 300 ticks");
        assert!(e[topic] == r[topic], "{topic}: what crossed DDS differs from what the embedded run simulated");
    }
    assert_eq!(e["/ga/generation"].len(), 3);
    assert_eq!(r["/ga/generation"].len(), 3);
    assert_eq!(r["/kilobots/diagnostics"].len(), 3, "one per evaluation");
}

#[test]
fn a_simulator_and_a_ga_started_with_different_flags_say_so() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 77;
    let _sim = Killed(
        Command::new(bin_dir().join("kilobot_sim_node"))
            .args(["exp1a", "--setting", "N", "--robots", "4", "--ticks", "1000"])
            .env("ROS_DOMAIN_ID", DOMAIN.to_string())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let _ctl = Killed(
        Command::new(bin_dir().join("kilobot_controller_node"))
            .args(["exp1a", "--setting", "N", "--robot-count", "4"])
            .env("ROS_DOMAIN_ID", DOMAIN.to_string())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(bin_dir().join("ga_node"))
        .args([
            "exp1a",
            "--setting",
            "N",
            "--robots",
            "4",
            "--ticks",
            "300",
            "--trials",
            "1",
            "--generations",
            "1",
            "-q",
        ])
        .args(["--record", "none", "--out", dir.path().join("ga").to_str().unwrap()])
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the simulator runs another configuration"), "{err}");
    assert!(!dir.path().join("ga/generations.csv").exists(), "nothing written from a mismatched graph");
}

#[test]
fn a_killed_ga_node_resumes_over_the_running_graph_to_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 78;
    let flags = ["exp1a", "--setting", "N", "--trials", "1", "--generations", "8", "--ticks", "300", "--robots", "8"];
    let node = |bin: &str, extra: &[&str]| {
        Killed(
            Command::new(bin_dir().join(bin))
                .args(flags)
                .args(extra)
                .env("ROS_DOMAIN_ID", DOMAIN.to_string())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let _sim = node("kilobot_sim_node", &[]);
    // The controller node takes the robot count as --robot-count.
    let _ctl = Killed(
        Command::new(bin_dir().join("kilobot_controller_node"))
            .args(["exp1a", "--setting", "N", "--robot-count", "8"])
            .env("ROS_DOMAIN_ID", DOMAIN.to_string())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let dir = tempfile::tempdir().unwrap();
    let (emb, ros) = (dir.path().join("emb"), dir.path().join("ros"));
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(flags).args([
        "-q",
        "--record",
        "none",
        "--out",
        emb.to_str().unwrap(),
    ]));
    let ga = |extra: &[&str]| {
        let mut c = Command::new(bin_dir().join("ga_node"));
        c.args(["-q", "--record", "none"]).args(extra).env("ROS_DOMAIN_ID", DOMAIN.to_string());
        c
    };
    let mut first = Killed(ga(&flags).args(["--out", ros.to_str().unwrap()]).stderr(Stdio::null()).spawn().unwrap());
    // Kill it once it has checkpointed a few generations, in the middle of the run.
    let journal = ros.join("checkpoints/N_trial00.log");
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let lines = std::fs::read_to_string(&journal).map(|t| t.lines().count()).unwrap_or(0);
        if lines >= 3 {
            break;
        }
        assert!(first.0.try_wait().unwrap().is_none(), "ga_node ended before it was killed");
        assert!(Instant::now() < deadline, "ga_node checkpointed nothing in 120 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    let done = std::fs::read_to_string(&journal).unwrap().lines().count();
    assert!(done < 8, "ga_node finished before the kill");
    let o = run(ga(&["--resume", ros.to_str().unwrap()]));
    assert!(o.status.success());
    let read = |p: &Path| std::fs::read(p.join("generations.csv")).unwrap();
    assert_eq!(read(&emb), read(&ros), "a resumed ga_node wrote other rows than the embedded run");
    // It continued: the journal holds each generation once (a restart would have added its own).
    assert_eq!(std::fs::read_to_string(&journal).unwrap().lines().count(), 8);
}

/// A sample of someone else's layout, 1 byte long, under our type names.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone)]
struct Garbage {
    byte: u8,
}
impl ros2_client::Message for Garbage {}

#[test]
fn malformed_samples_from_a_hostile_peer_are_dropped_and_the_run_is_unchanged() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 79;
    let dir = tempfile::tempdir().unwrap();
    let (emb, ros) = (dir.path().join("emb"), dir.path().join("ros"));
    run(kilobots(DOMAIN, &["--out", emb.to_str().unwrap()]));
    // The peer: 1-byte samples typed as our commands and readings, on robot 0's topics.
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN).unwrap();
    let mut node =
        ctx.new_node(NodeName::new("/", "hostile").unwrap(), NodeOptions::new().enable_rosout(false)).unwrap();
    let publisher = |node: &mut ros2_client::dds::Node, name: &str, ty: MessageTypeName| {
        let t = node.create_topic(&Name::new("/kilobot_0", name).unwrap(), ty, &qos(false)).unwrap();
        node.create_publisher::<Garbage>(&t, None).unwrap()
    };
    let cmd = publisher(&mut node, "motor_cmd", type_name::<wire::MotorCommand>());
    let light = publisher(&mut node, "light", type_name::<wire::LightReading>());
    let mut graph = Killed(
        kilobots(DOMAIN, &["--transport", "ros2", "--out", ros.to_str().unwrap()])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut sent = 0;
    while graph.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "the graph did not finish under a stream of malformed samples");
        let _ = cmd.publish(Garbage { byte: 0xff });
        let _ = light.publish(Garbage { byte: 0xff });
        sent += 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = graph.0.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(graph.0.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(status.success(), "the run ended on a malformed sample: {err}");
    assert!(sent > 20, "only {sent} malformed samples went out");
    assert!(err.contains("on /kilobot_0/motor_cmd (malformed sample)"), "the simulator did not say: {err}");
    let read = |p: &Path| std::fs::read(p.join("generations.csv")).unwrap();
    assert_eq!(read(&emb), read(&ros), "malformed samples changed the results");
}
