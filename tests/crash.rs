//! Crash safety of runs and their bags: Ctrl-C (SIGINT) stops after the
//! current generation and still writes the results and a finished bag
//! (summary and metadata.yaml), exit code 130; after a SIGKILL, the messages
//! of every complete chunk of a live recording are still readable
//! (`kilobots inspect --recover`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn kilobots() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kilobots"))
}

fn wait_until(what: &str, timeout: Duration, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("generations.csv")).map_or(0, |s| s.lines().count().saturating_sub(1))
}

#[test]
fn ctrl_c_writes_the_results_so_far_and_a_finished_bag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let child = kilobots()
        .args(["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "100000", "--ticks", "500"])
        .args(["--robots", "20", "-q", "--jobs", "1", "--out", out.to_str().unwrap()])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", String::from_utf8_lossy(&o.stderr));
    let n = rows(&out);
    assert!((1..100000).contains(&n), "{n} generations written");
    assert!(out.join("populations/N_trial00.json").exists());
    assert!(out.join("bag/metadata.yaml").exists(), "metadata.yaml written");
    let i = kilobots().args(["inspect", out.join("bag").to_str().unwrap()]).output().unwrap();
    assert!(i.status.success(), "the bag has its summary: {}", String::from_utf8_lossy(&i.stderr));
    let text = String::from_utf8_lossy(&i.stdout);
    assert!(text.lines().any(|l| l.contains("/ga/generation") && l.contains(&n.to_string())), "{text}");
}

#[test]
fn after_sigkill_the_complete_chunks_of_a_live_recording_are_readable() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mcap = out.join("bag/bag_0.mcap");
    let mut child = kilobots()
        .args(["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "1000", "--ticks", "2000"])
        .args(["--robots", "10", "-q", "--transport", "ros2", "--record", "all", "--out", out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "91")
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until("a few MB of bag", Duration::from_secs(90), || {
        std::fs::metadata(&mcap).is_ok_and(|m| m.len() > 3_000_000)
    });
    child.kill().unwrap();
    child.wait().unwrap();
    let plain = kilobots().args(["inspect", mcap.to_str().unwrap()]).output().unwrap();
    assert_eq!(plain.status.code(), Some(2), "a killed bag has no summary");
    let o = kilobots().args(["inspect", mcap.to_str().unwrap(), "--recover", "--config"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let clocks: u64 = text
        .lines()
        .find(|l| l.trim_start().starts_with("/clock "))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(clocks > 100, "recovered {clocks} /clock messages:\n{text}");
    assert!(text.contains("name: exp1a"), "the config is recovered too");
}
