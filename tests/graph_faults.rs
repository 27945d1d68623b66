//! Faults of a ROS 2 graph of separate processes, as users run it (a
//! simulator node, a controller node and ga_node, on loopback DDS, a
//! domain of their own): a controller or the simulator killed in the middle
//! of an evaluation, and restarted, gives the run the embedded run's bytes;
//! a controller that stays dead ends the run with its robots named; a
//! second writer of one robot's commands is an error naming the robot; a
//! stop signal ends a GA that waits on a dead peer at once; a GA frozen
//! (SIGSTOP) past its lease goes on where it was after SIGCONT. Recovering
//! takes about 15 s: DDS forgets a killed process only when its lease (10 s,
//! `kilobot_ros::net::LEASE`) runs out (CONTROLLERS.md, "What a fault gives").

mod graph;

use graph::{Killed, bin_dir, one_graph_at_a_time, run};
use kilobot_msgs as wire;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Evaluations of about a second each on this machine: long enough to kill a node in one.
const FLAGS: [&str; 11] =
    ["exp1a", "--setting", "N", "--trials", "1", "--generations", "4", "--ticks", "12000", "--robots", "8"];

fn node(domain: u16, bin: &str, args: &[&str], stderr: &Path) -> Killed {
    let err = std::fs::File::create(stderr).unwrap();
    Killed(
        Command::new(bin_dir().join(bin))
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stderr(err)
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

fn sim(domain: u16, dir: &Path, name: &str) -> Killed {
    node(domain, "kilobot_sim_node", &FLAGS, &dir.join(name))
}

fn controllers(domain: u16, dir: &Path, name: &str) -> Killed {
    node(domain, "kilobot_controller_node", &["exp1a", "--setting", "N", "--robot-count", "8"], &dir.join(name))
}

fn ga(domain: u16, dir: &Path, extra: &[&str]) -> Killed {
    let out = dir.join("ga");
    let mut args: Vec<&str> = FLAGS.to_vec();
    args.extend(["-q", "--record", "none", "--out", out.to_str().unwrap()]);
    args.extend(extra);
    node(domain, "ga_node", &args, &dir.join("ga.err"))
}

/// The embedded run's generations.csv for FLAGS.
fn embedded(dir: &Path) -> Vec<u8> {
    let out = dir.join("emb");
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(FLAGS).args([
        "-q",
        "--record",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]));
    std::fs::read(out.join("generations.csv")).unwrap()
}

/// Waits until ga_node has finished `n` generations (its checkpoint journal).
fn after_generations(dir: &Path, n: usize, ga: &mut Killed) {
    let journal = dir.join("ga/checkpoints/N_trial00.log");
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::read_to_string(&journal).map(|t| t.lines().count()).unwrap_or(0) < n {
        assert!(ga.0.try_wait().unwrap().is_none(), "ga_node ended early: {}", stderr(dir));
        assert!(Instant::now() < deadline, "ga_node finished no generation in 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("ga.err")).unwrap_or_default()
}

/// Waits for ga_node to exit, at most `limit`; its exit status.
fn exit_within(ga: &mut Killed, limit: Duration) -> std::process::ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = ga.0.try_wait().unwrap() {
            return status;
        }
        assert!(Instant::now() < deadline, "ga_node still runs after {limit:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_controller_killed_mid_evaluation_is_named_and_when_restarted_the_run_ends_with_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 81;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let _sim = sim(DOMAIN, d, "sim.err");
    let mut ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &[]);
    after_generations(d, 1, &mut ga);
    std::thread::sleep(Duration::from_millis(300)); // into the next evaluation
    ctl.0.kill().unwrap();
    let killed = Instant::now();
    // Named within the graph's timeouts (see the stop-signal test below for
    // the 30 s handshake, should the kill land before the first tick).
    while !stderr(d).contains("controller for robots 0-7 silent since tick") {
        assert!(killed.elapsed() < Duration::from_secs(45), "the silent controller was not named: {}", stderr(d));
        std::thread::sleep(Duration::from_millis(20));
    }
    let _again = controllers(DOMAIN, d, "ctl2.err");
    let status = exit_within(&mut ga, Duration::from_secs(240));
    assert!(status.success(), "the run did not recover: {}", stderr(d));
    assert_eq!(std::fs::read(d.join("ga/generations.csv")).unwrap(), want, "a repeated evaluation changed the results");
}

#[test]
fn a_controller_that_stays_dead_ends_the_run_with_its_robots_named() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 82;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let _sim = sim(DOMAIN, d, "sim.err");
    let mut ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &["--rejoin-timeout", "5"]);
    after_generations(d, 1, &mut ga);
    ctl.0.kill().unwrap();
    let status = exit_within(&mut ga, Duration::from_secs(60));
    assert!(!status.success(), "a run without controllers succeeded");
    let err = stderr(d);
    assert!(err.contains("controller for robots 0-7 did not answer set_lut within 5s"), "{err}");
    // Whether the kill came during an evaluation or while the next LUTs were
    // being loaded, the GA first waited for the controller to come back.
    assert!(err.contains("loading their LUTs again"), "{err}");
    // What had run is kept: the first generation's row.
    let rows = std::fs::read_to_string(d.join("ga/checkpoints/N_trial00.log")).unwrap();
    assert!(!rows.is_empty());
}

#[test]
fn a_stop_signal_while_the_ga_waits_on_a_dead_controller_ends_the_run_at_once_keeping_what_ran() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 84;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let _sim = sim(DOMAIN, d, "sim.err");
    let mut ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &[]);
    after_generations(d, 1, &mut ga);
    ctl.0.kill().unwrap();
    let killed = Instant::now();
    // The GA hears of it within the graph's timeouts: 2 s without a tick's
    // command, 5 s without a set_lut answer, or, when the kill lands between
    // the LUTs' loading and the evaluation's first tick, the simulator's 30 s
    // handshake (a window of milliseconds, which a run of this test once hit).
    while !stderr(d).contains("loading their LUTs again") {
        assert!(killed.elapsed() < Duration::from_secs(45), "the GA did not notice the dead controller: {}", stderr(d));
        std::thread::sleep(Duration::from_millis(20));
    }
    // It now waits up to --rejoin-timeout (90 s) for the controller; SIGTERM ends that wait.
    run(Command::new("kill").args(["-TERM", &ga.0.id().to_string()]));
    let status = exit_within(&mut ga, Duration::from_secs(10));
    assert_eq!(status.code(), Some(143), "{}", stderr(d));
    let rows = std::fs::read_to_string(d.join("ga/generations.csv")).unwrap();
    assert!(rows.lines().count() >= 2, "the finished generation was not written: {rows}");
}

#[test]
fn a_simulator_killed_mid_evaluation_and_restarted_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 83;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let mut first = sim(DOMAIN, d, "sim.err");
    let _ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &[]);
    after_generations(d, 1, &mut ga);
    std::thread::sleep(Duration::from_millis(300));
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let _again = sim(DOMAIN, d, "sim2.err");
    let status = exit_within(&mut ga, Duration::from_secs(240));
    assert!(status.success(), "the run did not recover: {}", stderr(d));
    assert_eq!(
        std::fs::read(d.join("ga/generations.csv")).unwrap(),
        want,
        "the restarted simulator changed the results"
    );
}

#[test]
fn a_second_writer_of_one_robots_commands_is_an_error_naming_the_robot() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 84;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A stranger publishing well-formed commands for robot 3, for every tick.
    let ctx = kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, DOMAIN).unwrap();
    let mut node = kilobot_ros::endpoint::node(&ctx, "/", "stranger").unwrap();
    let topic = wire::topics::Topic::Robot(3, wire::topics::RobotTopic::MotorCmd);
    let t = kilobot_ros::endpoint::topic(&mut node, topic, &kilobot_ros::qos::of(topic.delivery())).unwrap();
    let stranger = node.create_publisher::<wire::MotorCommand>(&t, None).unwrap();
    let _sim = sim(DOMAIN, d, "sim.err");
    let _ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &[]);
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut tick = 0;
    let status = loop {
        if let Some(status) = ga.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "the run went on beside a second writer: {}", stderr(d));
        let _ = stranger.publish(wire::MotorCommand { tick, left: 1.0, right: 0.0 });
        tick += 1;
        std::thread::sleep(Duration::from_millis(2));
    };
    assert!(!status.success(), "a run steered by a stranger succeeded");
    let err = stderr(d);
    assert!(err.contains("robot 3 has two command publishers"), "{err}");
}

#[test]
fn a_ga_node_frozen_past_its_lease_goes_on_and_the_run_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    const DOMAIN: u16 = 86;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let _sim = sim(DOMAIN, d, "sim.err");
    let _ctl = controllers(DOMAIN, d, "ctl.err");
    let mut ga = ga(DOMAIN, d, &[]);
    after_generations(d, 1, &mut ga);
    // Frozen, not dead, for longer than its 10 s lease: the simulator and
    // the controllers drop its participant, and its own wait for events is
    // interrupted when it continues. It must find them again by itself.
    let pid = ga.0.id() as i32;
    // SAFETY: kill(2) on our own child, not yet reaped.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    std::thread::sleep(kilobot_ros::net::LEASE + Duration::from_secs(5));
    // SAFETY: as above.
    unsafe { libc::kill(pid, libc::SIGCONT) };
    let status = exit_within(&mut ga, Duration::from_secs(180));
    assert!(status.success(), "the run did not go on after the freeze: {}", stderr(d));
    assert_eq!(std::fs::read(d.join("ga/generations.csv")).unwrap(), want, "the freeze changed the results");
}
