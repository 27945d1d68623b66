//! The secured graph (DDS Security as SROS2 sets it up), each test in a
//! network namespace of its own: a keystore and its enclaves made with
//! `kilobots security`; a secure run gives the embedded run's bytes (over
//! `--transport ros2` and `launch_scripts/evolve.sh`); a stranger without
//! credentials, or with a certificate from another CA, neither loads a LUT
//! nor changes a result (while on a plain graph the same stranger does load
//! its LUT); a controller enclave for robots 0-9 cannot publish for robot
//! 10; the per-robot path at 50 robots gives the embedded bytes secured too;
//! a secured `kilobots replay --publish` reaches secured readers only;
//! and bad security files are one clear line and exit 2.
//!
//! Not tested here: a secure peer of another vendor. Cyclone DDS's Python
//! wheel (the peer of tests/ros_tools.rs) ships without its security
//! plugins (no libdds_security_*), so it can only be a stranger.

mod graph;

use graph::{bin_dir, in_own_network_namespace, one_graph_at_a_time, run};
use kilobot_msgs::topics::Namespace;
use kilobot_ros::security::keystore::{create_enclave_issued_at, create_foreign_identity};
use kilobot_ros::security::permissions::Robots;
use kilobot_ros::security::{Enclave, Role, Security};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// A small run: 10 robots, 300 ticks, 3 generations, seed 7.
const SMALL: [&str; 13] = graph::small_run("1");

fn kilobots(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kilobots"));
    c.args(args);
    c
}

fn evolve(out: &Path, extra: &[&str]) -> Command {
    evolve_for(SMALL[6], out, extra)
}

/// [`evolve`] with SMALL's run but `generations` generations.
fn evolve_for(generations: &str, out: &Path, extra: &[&str]) -> Command {
    let mut args = SMALL;
    assert_eq!(args[5], "--generations");
    args[6] = generations;
    let mut c = kilobots(&["evolve"]);
    c.args(args).args(["-q", "--record", "none", "--out", out.to_str().unwrap()]).args(extra);
    c
}

fn csv(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("generations.csv")).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A keystore with the graph's four enclaves, made as a user makes it.
fn keystore(dir: &Path) -> PathBuf {
    let ks = dir.join("keystore");
    run(kilobots(&["security", "create-keystore", ks.to_str().unwrap()]));
    let names = ["/kilobots/sim", "/kilobots/controllers", "/kilobots/ga", "/kilobots/recorder"];
    run(kilobots(&["security", "create-enclave", ks.to_str().unwrap()]).args(names));
    ks
}

/// A temporary folder with a keystore (returned) and the embedded run's results in `emb/`.
fn keystore_and_embedded_run() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    run(evolve(&dir.path().join("emb"), &[]));
    (dir, ks)
}

#[test]
fn a_secure_run_gives_the_embedded_bytes_over_the_cli_and_the_launch_script() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let (dir, ks) = keystore_and_embedded_run();
        let d = dir.path();
        let o = run(evolve(&d.join("sec"), &["--transport", "ros2", "--secure", ks.to_str().unwrap()]));
        assert_eq!(csv(&d.join("emb")), csv(&d.join("sec")), "the secure run differs: {}", stderr(&o));
        // Among our own nodes DDS Security refuses nothing.
        assert!(!stderr(&o).contains("DDS Security so far"), "{}", stderr(&o));
        // evolve.sh: its nodes secured by the SROS2 variables alone, enforced.
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/evolve.sh");
        let o = run(Command::new("bash")
            .arg(script)
            .args(SMALL)
            .args(["-q", "--record", "none", "--out", d.join("sh").to_str().unwrap()])
            .env("KILOBOTS_BIN", bin_dir())
            .env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_STRATEGY", "Enforce")
            .env("ROS_SECURITY_KEYSTORE", &ks));
        assert_eq!(csv(&d.join("emb")), csv(&d.join("sh")), "evolve.sh secured differs: {}", stderr(&o));
    });
}

/// The per-robot path at the paper's 50 robots, secured: 50 controller nodes
/// in one participant, so a few hundred endpoint pairs exchange keys in one
/// burst. Until rustdds patch 16 the key-exchange messages beyond 64 could be
/// dropped unread and some robots never heard their readings (the run gave up
/// after its set_lut timeout).
#[test]
fn a_secured_per_robot_graph_of_50_robots_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let ks = keystore(d);
        let fifty = |out: &Path| {
            let mut c = kilobots(&["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "2"]);
            c.args(["--ticks", "100", "--robots", "50", "--seed", "7", "-q", "--record", "none", "--out"]).arg(out);
            c
        };
        run(fifty(&d.join("emb")));
        let o =
            run(fifty(&d.join("sec")).args(["--transport", "ros2", "--lockstep", "per-robot", "--secure"]).arg(&ks));
        assert_eq!(csv(&d.join("emb")), csv(&d.join("sec")), "the secured per-robot run differs: {}", stderr(&o));
    });
}

/// A peer that, until stopped, loads an all-forward LUT into robot 0's
/// controller through `set_lut` (as a GA would) and publishes full-speed
/// commands on `/kilobot_0/motor_cmd` (where its own DDS lets it); it
/// counts the LUTs a controller accepted.
struct Stranger {
    stop: Arc<AtomicBool>,
    loaded: Arc<AtomicU64>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Stranger {
    /// On a participant secured with `enclave`, or plain.
    fn start(enclave: Option<Enclave>) -> Stranger {
        let (stop, loaded) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicU64::new(0)));
        let (s, l) = (stop.clone(), loaded.clone());
        let thread = std::thread::spawn(move || {
            let reach = kilobot_ros::net::Reach::Localhost;
            let ctx = kilobot_ros::net::secure_context(reach, enclave.as_ref()).unwrap();
            let mut client = kilobot_ros::client::GraphClient::new_in(&ctx, &Namespace::default(), &[0]).unwrap();
            client.patience.first_contact = Duration::from_millis(300);
            client.patience.silence = Duration::from_millis(300);
            let mut node = kilobot_ros::endpoint::node(&ctx, "/", "stranger").unwrap();
            let topic = kilobot_msgs::topics::Topic::Robot(0, kilobot_msgs::topics::RobotTopic::MotorCmd);
            let qos = kilobot_ros::qos::of(topic.delivery());
            // Where its own permissions forbid commands (a forged GA's), it only loads LUTs.
            let cmd = kilobot_ros::endpoint::topic(&mut node, topic, &qos)
                .ok()
                .and_then(|t| node.create_publisher::<kilobot_msgs::MotorCommand>(&t, None).ok());
            let genes = vec![1.0; 20];
            let mut tick = 0;
            while !s.load(Ordering::Relaxed) {
                if client.set_luts(&[(0, &genes)], false).is_ok() {
                    l.fetch_add(1, Ordering::Relaxed);
                }
                for _ in 0..20 {
                    if let Some(cmd) = &cmd {
                        let _ = cmd.publish(kilobot_msgs::MotorCommand { tick, left: 1.0, right: 1.0 });
                    }
                    tick += 1;
                }
            }
        });
        Stranger { stop, loaded, thread: Some(thread) }
    }

    /// Stops it: how many LUTs it loaded.
    fn finish(mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap();
        self.loaded.load(Ordering::Relaxed)
    }
}

/// Runs `cmd` (a graph) to the end with `stranger` beside it.
fn beside(stranger: Stranger, mut cmd: Command) -> (Output, u64) {
    let o = cmd.stderr(Stdio::piped()).output().unwrap();
    (o, stranger.finish())
}

#[test]
fn a_stranger_without_credentials_loads_no_lut_and_changes_nothing() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let (dir, ks) = keystore_and_embedded_run();
        let d = dir.path();
        // The control: on a plain graph the same stranger gets its LUT loaded.
        // That graph runs (far longer than SMALL) until it has, or a minute passed.
        let stranger = Stranger::start(None);
        let mut plain = evolve_for("100000", &d.join("plain"), &["--transport", "ros2"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while stranger.loaded.load(Ordering::Relaxed) == 0 && start.elapsed() < Duration::from_secs(60) {
            if plain.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let exited = plain.try_wait().unwrap();
        let _ = plain.kill();
        let _ = plain.wait();
        let loaded = stranger.finish();
        assert!(
            loaded > 0,
            "the stranger never reached a plain graph in 60 s (graph exited: {exited:?}), so this test proves nothing"
        );
        let secure = evolve(&d.join("sec"), &["--transport", "ros2", "--secure", ks.to_str().unwrap()]);
        let (o, loaded) = beside(Stranger::start(None), secure);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(loaded, 0, "a participant without credentials loaded a LUT into a secure graph");
        assert_eq!(csv(&d.join("emb")), csv(&d.join("sec")), "the stranger changed a secure run");
        // The simulator says what it refused (rustdds patch 17's counts).
        assert!(stderr(&o).contains("participants refused: "), "{}", stderr(&o));
    });
}

/// Counts the `/clock` messages a participant (secured with `enclave`, or
/// plain) receives while `cmd` runs.
fn clocks_heard_during(enclave: Option<Enclave>, mut cmd: Command) -> (Output, usize) {
    let ctx = kilobot_ros::net::secure_context(kilobot_ros::net::Reach::Localhost, enclave.as_ref()).unwrap();
    let mut node = kilobot_ros::endpoint::node(&ctx, "/", "clock_listener").unwrap();
    let topic = kilobot_msgs::topics::Topic::Clock;
    let t = kilobot_ros::endpoint::topic(&mut node, topic, &kilobot_ros::qos::of(topic.delivery())).unwrap();
    let sub = node.create_subscription::<kilobot_msgs::Clock>(&t, None).unwrap();
    let mut child = cmd.stderr(Stdio::piped()).spawn().unwrap();
    let mut heard = 0;
    while child.try_wait().unwrap().is_none() {
        while let Ok(Some(_)) = sub.take() {
            heard += 1;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    (child.wait_with_output().unwrap(), heard)
}

#[test]
fn a_secured_replay_reaches_only_secured_readers() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let ks = keystore(d);
        run(kilobots(&["security", "create-enclave", ks.to_str().unwrap(), "/kilobots/replay"]));
        let out = d.join("run");
        run(kilobots(&["evolve"]).args(SMALL).args(["-q", "--record", "final", "--out", out.to_str().unwrap()]));
        let replay = || {
            let mut c = kilobots(&["replay", out.join("bag").to_str().unwrap(), "--publish", "--rate", "0"]);
            c.args(["--settle-ms", "3000", "--secure", ks.to_str().unwrap()]);
            c
        };
        let recorder = Security::enforced(&ks).enclave("/kilobots/recorder").unwrap();
        let (o, heard) = clocks_heard_during(recorder, replay());
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(heard > 0, "a reader of the keystore heard nothing of a secured replay: {}", stderr(&o));
        let (o, heard) = clocks_heard_during(None, replay());
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(heard, 0, "a reader without credentials heard a secured replay");
        // An enclave that may not publish the bag's topics is refused before anything goes out.
        let (o, _) = clocks_heard_during(None, {
            let mut c = replay();
            c.args(["--enclave", "/kilobots/ga"]);
            c
        });
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("enclave /kilobots/ga may not publish"), "{}", stderr(&o));
    });
}

#[test]
fn a_certificate_from_another_ca_is_refused_by_the_graph() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let (dir, ks) = keystore_and_embedded_run();
        let d = dir.path();
        // The GA's enclave, its files copied, its identity replaced by one
        // from a stranger's CA under the same name; governance and
        // permissions stay the keystore's own, validly signed.
        let forged = d.join("forged");
        std::fs::create_dir(&forged).unwrap();
        for f in kilobot_ros::security::ENCLAVE_FILES {
            std::fs::copy(ks.join("enclaves/kilobots/ga").join(f), forged.join(f)).unwrap();
        }
        create_foreign_identity(&forged, "/kilobots/ga").unwrap();
        let enclave = Enclave::open("/kilobots/ga", &forged).expect("the forged enclave is consistent in itself");
        let secure = evolve(&d.join("sec"), &["--transport", "ros2", "--secure", ks.to_str().unwrap()]);
        let (o, loaded) = beside(Stranger::start(Some(enclave)), secure);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(loaded, 0, "a participant with another CA's certificate loaded a LUT");
        assert_eq!(csv(&d.join("emb")), csv(&d.join("sec")), "the forged participant changed the run");
        assert!(stderr(&o).contains("participants refused: "), "{}", stderr(&o));
        // Our own nodes refuse a certificate that the keystore's identity CA
        // did not issue, before they start: a copy of the keystore whose GA
        // enclave holds the stranger's certificate and key.
        let bad_ks = d.join("bad_keystore");
        run(Command::new("cp").arg("-a").arg(&ks).arg(&bad_ks));
        for f in ["cert.pem", "key.pem"] {
            std::fs::copy(forged.join(f), bad_ks.join("enclaves/kilobots/ga").join(f)).unwrap();
        }
        let o = Command::new(bin_dir().join("ga_node"))
            .args(SMALL)
            .args(["-q", "--record", "none", "--out", d.join("ga").to_str().unwrap()])
            .args(["--secure", bad_ks.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("cert.pem: not issued by this keystore's identity CA"), "{}", stderr(&o));
    });
}

#[test]
fn a_controller_enclave_for_robots_0_to_9_cannot_publish_for_robot_10() {
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let dir = tempfile::tempdir().unwrap();
        let ks = keystore(dir.path());
        let o = run(kilobots(&["security", "create-enclave", ks.to_str().unwrap(), "/team_a/controllers"])
            .args(["--robots", "0-9"]));
        assert!(String::from_utf8_lossy(&o.stdout).contains("controllers of robots 0-9 only"));
        // Our node refuses to start for robot 10 with it: one line, exit 2.
        let o = Command::new(bin_dir().join("kilobot_controller_node"))
            .args(["exp1a", "--setting", "N", "--robots", "10", "--robot-count", "20"])
            .args(["--secure", ks.to_str().unwrap(), "--enclave", "/team_a/controllers"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("team_a/controllers/permissions.p7s: enclave /team_a/controllers may not"), "{err}");
        assert!(err.contains("kilobot_10/"), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        // And DDS itself refuses the writer to a participant that skips our check.
        let enclave = Security::enforced(&ks).enclave("/team_a/controllers").unwrap().unwrap();
        let ctx = kilobot_ros::net::secure_context(kilobot_ros::net::Reach::Localhost, Some(&enclave)).unwrap();
        let mut node = kilobot_ros::endpoint::node(&ctx, "/", "team_a").unwrap();
        let publish = |node: &mut ros2_client::dds::Node, robot: usize| -> Result<(), String> {
            let topic = kilobot_msgs::topics::Topic::Robot(robot, kilobot_msgs::topics::RobotTopic::MotorCmd);
            let qos = kilobot_ros::qos::of(topic.delivery());
            let t = kilobot_ros::endpoint::topic(node, topic, &qos).map_err(|e| e.to_string())?;
            node.create_publisher::<kilobot_msgs::MotorCommand>(&t, None).map(|_| ()).map_err(|e| e.to_string())
        };
        assert!(publish(&mut node, 3).is_ok(), "robot 3 is this enclave's");
        let refused = publish(&mut node, 10).expect_err("DDS let the enclave of robots 0-9 publish for robot 10");
        assert!(refused.contains("security"), "{refused}");
        // The role grants what the node does, and no more.
        let role = Role::Controllers(Robots::Only((0..10).collect()));
        enclave.check_allows(&role.accesses("", &Robots::All)).unwrap();
    });
}

#[test]
fn bad_security_files_are_one_line_and_exit_2() {
    if !graph::have_root_namespaces() {
        return;
    }
    in_own_network_namespace(|| {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let ks = keystore(d);
        let ks_s = ks.to_str().unwrap();
        let secure = |extra: &[&str], env: &[(&str, &str)]| {
            let mut c = evolve(&d.join("out"), &["--transport", "ros2"]);
            c.args(extra).envs(env.iter().copied());
            let o = c.output().unwrap();
            assert_eq!(o.status.code(), Some(2), "{c:?}: {}", stderr(&o));
            assert_eq!(stderr(&o).lines().count(), 1, "not one line: {}", stderr(&o));
            stderr(&o)
        };
        let missing = d.join("no_such_keystore");
        let e = secure(&["--secure", missing.to_str().unwrap()], &[]);
        assert!(e.contains("no_such_keystore: no such keystore"), "{e}");
        let e = secure(&[], &[("ROS_SECURITY_ENABLE", "true")]);
        assert!(e.contains("ROS_SECURITY_KEYSTORE: not set"), "{e}");
        let e = secure(&["--secure", ks_s], &[("ROS_SECURITY_ENCLAVE_OVERRIDE", "/nobody")]);
        assert!(e.contains("enclaves/nobody: no such enclave"), "{e}");
        // An expired certificate: the GA's enclave issued eleven years ago.
        let eleven_years_ago = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs()
            as i64
            - 11 * 365 * 86_400;
        std::fs::remove_file(ks.join("enclaves/kilobots/ga/cert.pem")).unwrap();
        create_enclave_issued_at(&ks, "/kilobots/ga", &Role::Ga, 0, eleven_years_ago).unwrap();
        let e = secure(&["--secure", ks_s], &[]);
        assert!(e.contains("enclaves/kilobots/ga/cert.pem: certificate expired on"), "{e}");
        // Permissions that do not cover what the node does: the sim's
        // enclave with a GA's permissions.
        std::fs::remove_file(ks.join("enclaves/kilobots/ga/cert.pem")).unwrap();
        create_enclave_issued_at(&ks, "/kilobots/ga", &Role::Ga, 0, eleven_years_ago + 11 * 365 * 86_400).unwrap();
        // A keystore made for domain 0 used on another: the domain named, not every topic.
        let e = secure(&["--secure", ks_s], &[("ROS_DOMAIN_ID", "6")]);
        assert!(e.contains("may act on domain 0 only, and this participant is on domain 6 (ROS_DOMAIN_ID)"), "{e}");
        run(kilobots(&["security", "create-enclave", ks_s, "/kilobots/sim", "--role", "ga"]));
        let e = secure(&["--secure", ks_s], &[]);
        assert!(e.contains("enclaves/kilobots/sim/permissions.p7s: enclave /kilobots/sim may not"), "{e}");
        // And a permissive strategy runs a participant whose enclave is missing without security.
        let plain = Security::from_vars(None, None, |k| {
            [("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", ks_s)]
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        })
        .unwrap();
        assert!(plain.is_on());
        assert_eq!(plain.enclave("/not/there").unwrap(), None);
    });
}
