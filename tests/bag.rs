//! Every run records a rosbag2 bag that ROS 2 tools read: the Python
//! readers rosbags (AnyReader) and mcap-ros2-support decode every message of
//! every topic from the definitions stored in the file alone, and the counts
//! match metadata.yaml (tests/read_bag.py; the readers are pinned in
//! tests/requirements.txt); so do Foxglove's own TypeScript readers
//! (tests/read_bag_foxglove.mjs; pinned in tests/package.json). A test
//! whose readers are not installed skips, naming them. The bag is
//! deterministic like the rest of the run, and `--record` chooses what goes in.

mod graph;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn evolve(out: &Path, record: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["evolve", "exp2a", "--setting", "NDM", "--trials", "2", "--generations", "2", "--ticks", "200"])
        .args(["--robots", "10", "--seed", "4", "-q", "--record", record, "--out", out.to_str().unwrap()])
        .output()
        .expect("kilobots runs")
}

/// `kilobots evolve EXP --setting N`, one trial of two generations of
/// `ticks` ticks with `robots` robots, default recording, into `out`.
fn evolve_n(out: &Path, exp: &str, ticks: u64, robots: usize) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["evolve", exp, "--setting", "N", "--trials", "1", "--generations", "2"])
        .args(["--ticks", &ticks.to_string(), "--robots", &robots.to_string(), "-q", "--out", out.to_str().unwrap()])
        .output()
        .expect("kilobots runs")
}

/// Whether the Python readers (tests/requirements.txt) are installed;
/// skips the test, saying how to install them, where not.
fn have_python_readers() -> bool {
    let check = "import rosbags.highlevel, mcap_ros2.reader, yaml";
    let ok = Command::new("python3").args(["-c", check]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if !ok {
        graph::skip(
            "needs python3 with rosbags, mcap-ros2-support and pyyaml: python3 -m pip install -r tests/requirements.txt",
        );
    }
    ok
}

fn read_with_python(bag: &Path) -> serde_json::Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_bag.py");
    let o = Command::new("python3").arg(script).arg(bag).output().expect("python3 runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "the Python readers failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&stdout).unwrap()
}

/// Foxglove's readers (@mcap/core, @mcap/support, @foxglove/rosmsg,
/// @foxglove/rosmsg2-serialization, pinned in tests/package.json) and
/// node: the reader script, which resolves them from tests/node_modules;
/// `None`, and the test skipped, where they are not installed.
fn foxglove_reader() -> Option<PathBuf> {
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let packages = ["@mcap/core", "@mcap/support", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization"];
    let node = Command::new("node").arg("--version").stdout(Stdio::null()).status().is_ok_and(|s| s.success());
    if node && packages.iter().all(|p| tests.join("node_modules").join(p).is_dir()) {
        Some(tests.join("read_bag_foxglove.mjs"))
    } else {
        graph::skip("needs node with Foxglove's readers: npm ci --prefix tests");
        None
    }
}

#[test]
fn foxglove_decodes_every_message_of_every_topic() {
    let Some(reader) = foxglove_reader() else { return };
    if !have_python_readers() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    // The bag: 43 topics, every generation's traffic.
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["evolve", "exp2a", "--setting", "NDM", "--trials", "1", "--generations", "2", "--ticks", "300"])
        .args(["--robots", "12", "--seed", "3", "-q", "--record", "all", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new("node").arg(&reader).arg(out.join("bag/bag_0.mcap")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(read["errors"], serde_json::json!([]), "Foxglove could not decode");
    let stated = read_with_python(&out.join("bag"))["stated"].clone();
    assert_eq!(stated.as_object().unwrap().len(), 43);
    assert_eq!(read["counts"], stated, "Foxglove's counts against metadata.yaml");
}

#[test]
fn a_recorded_bag_is_read_whole_by_rosbags_and_mcap_ros2() {
    if !have_python_readers() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = evolve(&out, "final");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = read_with_python(&out.join("bag"));
    let stated = &summary["stated"];
    // Full traffic of each trial's final generation: 200 ticks x 2 trials.
    assert_eq!(stated["/clock"], 400);
    assert_eq!(stated["/kilobot_9/motor_cmd"], 400);
    assert_eq!(stated["/kilobots/markers"], 2 * 20);
    // GA statistics and LUTs of every generation of every trial.
    assert_eq!(stated["/ga/generation"], 4);
    assert_eq!(stated["/ga/population"], 4);
    assert_eq!(stated["/kilobots/arena"], 1);
    assert_eq!(stated.as_object().unwrap().len(), 3 * 10 + 7, "per-robot topics plus 7 others");
    assert_eq!(summary["rosbags"], summary["stated"]);
    assert_eq!(summary["mcap_ros2"], summary["stated"]);
    assert_eq!(summary["types"]["/kilobots/markers"], "visualization_msgs__msg__MarkerArray");
    // Each topic's QoS, as the live graph offers it, in metadata.yaml and in the channel alike.
    assert_eq!(summary["qos_metadata"], summary["qos_channels"], "metadata.yaml and the channels disagree");
    let qos = |t: &str| summary["qos_metadata"][t].clone();
    assert_eq!(qos("/kilobots/arena"), serde_json::json!([["keep_last", 1, "reliable", "transient_local"]]));
    assert_eq!(qos("/kilobot_3/motor_cmd"), serde_json::json!([["keep_last", 16, "reliable", "volatile"]]));
    assert_eq!(qos("/kilobots/poses"), serde_json::json!([["keep_last", 100, "reliable", "volatile"]]));
    assert_eq!(summary["ros_distro"], "jazzy", "the rosbag2 metadata record");
    // RIHS01 type hashes, in metadata.yaml and the channels alike.
    assert_eq!(summary["hashes"], summary["channel_hashes"]);
    assert_eq!(summary["hashes"]["/clock"], kilobot_msgs::type_hash::rihs01(kilobot_msgs::Clock::ROS_TYPE).unwrap());
    assert!(summary["hashes"]["/kilobot_0/light"].as_str().unwrap().starts_with("RIHS01_"));

    // The same run writes the same bag, byte for byte.
    let again = dir.path().join("again");
    assert!(evolve(&again, "final").status.success());
    let read = |p: &Path| std::fs::read(p.join("bag/bag_0.mcap")).unwrap();
    assert!(read(&out) == read(&again), "the bag of the same run differs");
}

#[test]
fn record_modes_choose_what_goes_in() {
    if !have_python_readers() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let none = dir.path().join("none");
    assert!(evolve(&none, "none").status.success());
    assert!(!none.join("bag").exists());
    let stats = dir.path().join("stats");
    assert!(evolve(&stats, "stats").status.success());
    let summary = read_with_python(&stats.join("bag"));
    let topics: Vec<&String> = summary["stated"].as_object().unwrap().keys().collect();
    assert_eq!(topics, ["/ga/generation", "/ga/population", "/kilobots/arena"]);
    let gens = dir.path().join("gens");
    assert!(evolve(&gens, "gens=0").status.success());
    let summary = read_with_python(&gens.join("bag"));
    assert_eq!(summary["stated"]["/clock"], 400, "generation 0 of both trials");
    let all = dir.path().join("all");
    assert!(evolve(&all, "all").status.success());
    let summary = read_with_python(&all.join("bag"));
    assert_eq!(summary["stated"]["/clock"], 800, "both generations of both trials");
    let bad = evolve(&dir.path().join("bad"), "everything");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown record mode 'everything'"));
    let bad = evolve(&dir.path().join("bad"), "gens=1,x");
    assert_eq!(bad.status.code(), Some(2));
    assert!(!dir.path().join("bad").exists());
}

#[test]
fn inspect_prints_topics_counts_duration_and_config() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    assert!(evolve(&out, "final").status.success());
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["inspect", out.join("bag").to_str().unwrap(), "--config"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("topics: 37"), "{text}");
    assert!(
        text.lines().any(|l| l.contains("/clock") && l.contains("400") && l.contains(kilobot_msgs::Clock::ROS_TYPE)),
        "{text}"
    );
    assert!(text.contains("name: exp2a") && text.contains("kind: two_corners_one_off"), "the config is stored: {text}");
    // A cut-short file is an error with a reason, not a panic.
    let bytes = std::fs::read(out.join("bag/bag_0.mcap")).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots")).args(["inspect", cut.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cut short"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn replay_renders_the_recorded_poses_which_are_the_simulated_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = evolve_n(&out, "exp2a", 2500, 12);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (cfg, frames) = kilobot_report::replay::frames(&out.join("bag"), 1).unwrap();
    assert_eq!(frames.len(), 2500, "poses of every tick of the final generation");
    // The recorded swarm at tick 2000 of the final generation is the one the
    // snapshot (an independent re-run from the seed) draws.
    let (_, results) = kilobot_report::output::read_run(&out).unwrap();
    let snaps = kilobot_report::snapshot::final_generation_frames(&cfg, &results[0]).unwrap();
    let snap = snaps.iter().find(|f| f.tick == 2000).unwrap();
    let recorded = frames.iter().find(|f| f.tick == 2500 + 2000).expect("global tick of generation 1, local 2000");
    for (a, b) in recorded.poses.iter().zip(&snap.poses) {
        assert_eq!((a.x, a.y), (b.x, b.y));
        assert!((a.theta - b.theta).abs() < 1e-9);
    }
    assert_eq!(recorded.lights, snap.lights);
    let gif = dir.path().join("replay.gif");
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["replay", out.join("bag").to_str().unwrap(), "--render", gif.to_str().unwrap(), "--every", "250"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
}

/// Publishes a bag with `kilobots replay --publish` (extra flags `net`,
/// environment `env`) and records it again in this process through `ctx`:
/// the second bag holds the first's messages, topic by topic, in order.
fn replayed_and_recorded_again_holds_the_same_messages(
    ctx: kilobot_ros::rmw::Context,
    net: &[&str],
    env: (&str, &str),
) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = evolve_n(&out, "exp1a", 100, 6);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let original = out.join("bag");
    let info = kilobot_bag::inspect(&original).unwrap();
    let topics: Vec<(String, String)> = info.topics.iter().map(|(t, ty, _)| (t.clone(), ty.clone())).collect();

    // The recorder is this test's process; the player is another.
    let again = dir.path().join("again");
    let mut recorder = kilobot_ros::recorder::Recorder::new(&ctx, &topics, &again, "", 0.1, 0).unwrap();
    let mut player = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["replay", original.to_str().unwrap(), "--publish", "--rate", "200", "--settle-ms", "2000"])
        .args(net)
        .env(env.0, env.1)
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while player.try_wait().unwrap().is_none() && std::time::Instant::now() < deadline {
        recorder.drain().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert!(player.wait().unwrap().success(), "the player failed");
    std::thread::sleep(std::time::Duration::from_millis(300));
    recorder.finish().unwrap();

    let (a, b) = (kilobot_bag::messages_by_topic(&original).unwrap(), kilobot_bag::messages_by_topic(&again).unwrap());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same topics");
    for (topic, msgs) in &a {
        assert_eq!(msgs.len(), b[topic].len(), "{topic}: message count");
        assert!(msgs == &b[topic], "{topic}: the messages differ");
    }
}

#[test]
fn a_replayed_bag_published_and_recorded_again_holds_the_same_messages() {
    const DOMAIN: u16 = 81;
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN).unwrap();
    replayed_and_recorded_again_holds_the_same_messages(ctx.into(), &[], ("ROS_DOMAIN_ID", &DOMAIN.to_string()));
}

/// The same over Zenoh: the player and the recorder meet at a router this
/// test serves on a loopback port of its own.
#[test]
fn over_zenoh_a_replayed_bag_published_and_recorded_again_holds_the_same_messages() {
    let endpoint = graph::free_endpoint();
    let opts = kilobot_ros::net::ZenohOptions { connect: endpoint.clone(), serve_router: true };
    let _router = kilobot_ros::net::serve_zenoh_router(&opts).unwrap();
    let ctx = kilobot_ros::net::zenoh_context(&opts).unwrap();
    // RMW_IMPLEMENTATION=rmw_zenoh_cpp picks Zenoh, as for an rmw_zenoh user.
    let net = ["--zenoh-connect", endpoint.as_str()];
    replayed_and_recorded_again_holds_the_same_messages(ctx.into(), &net, ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp"));
}

#[test]
fn the_replayed_arena_reaches_a_latched_subscriber_that_joins_late() {
    const DOMAIN: u16 = 82;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = evolve_n(&out, "exp1a", 100, 6);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 2 x 100 ticks of 0.1 s at 4x: five seconds of replay after a 0.5 s settle.
    let mut player = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(["replay", out.join("bag").to_str().unwrap(), "--publish", "--rate", "4", "--settle-ms", "500"])
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(2));
    // Joins 2 s later, long after the arena (log time 0) went out, as RViz started late would.
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN).unwrap();
    let mut node = ctx
        .new_node(
            ros2_client::NodeName::new("/", "late_viewer").unwrap(),
            ros2_client::NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let latched = ros2_client::QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
        .durability(ros2_client::qos::Durability::TransientLocal)
        .history(ros2_client::qos::History::KeepLast { depth: 1 });
    let (pkg, ty) = kilobot_msgs::package_and_name(kilobot_msgs::MarkerArray::ROS_TYPE).unwrap();
    let topic = node
        .create_topic(
            &ros2_client::Name::new("/kilobots", "arena").unwrap(),
            ros2_client::MessageTypeName::new(pkg, ty),
            &latched,
        )
        .unwrap();
    let arena: ros2_client::dds::Subscription<kilobot_msgs::MarkerArray> =
        node.create_subscription(&topic, None).unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(3);
    let mut got = None;
    while got.is_none() && std::time::Instant::now() < deadline {
        got = arena.take().unwrap().map(|(m, _)| m);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(player.try_wait().unwrap().is_none(), "the replay ended before the late subscriber looked");
    let _ = player.kill();
    let _ = player.wait();
    let arena = got.expect("the late transient-local subscriber never got the arena");
    assert_eq!(arena.markers[0].ns, "arena");
}
