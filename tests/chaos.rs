//! Three minutes of seeded chaos on a real multi-worker run: the chaos
//! harness (`kilobot_chaos`, crates/kilobot_chaos) starts three simulator
//! workers and ga_node in network namespaces of their own, joined by a
//! bridge, and while the GA runs round after round of one experiment it
//! kills, freezes and restarts nodes (the GA resumed with `--resume`),
//! takes links down, drops and slows packets, sends malformed samples and
//! commands of a second publisher, and fills the output disk. Every round
//! must give the embedded run's generations.csv and population, no node may
//! die by itself, every recovery must come within the rejoin timeout, and
//! no process may be left behind. `KILOBOTS_CHAOS_SEED` picks another
//! schedule; a failed one replays with `benches/chaos.sh 3 SEED`.

mod graph;

use std::process::Command;

#[test]
fn three_minutes_of_seeded_chaos_end_with_the_embedded_bytes() {
    let _serial = graph::one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    if Command::new("nft").arg("--version").output().is_err() {
        graph::skip("the chaos harness drops packets with nft (Debian's nftables), which is not installed");
        return;
    }
    let seed = std::env::var("KILOBOTS_CHAOS_SEED").unwrap_or_else(|_| "2026".into());
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(graph::bin_dir().join("kilobot_chaos"))
        .args(["--minutes", "3", "--seed", &seed, "--bin-dir"])
        .arg(graph::bin_dir())
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let report = text.split("chaos report:").nth(1).unwrap_or_else(|| panic!("no report:\n{text}"));
    assert!(o.status.success(), "the chaos of seed {seed} failed:\n{text}");
    assert!(report.contains("round 1: generations.csv and population identical"), "{report}");
    assert!(!report.contains("DIFFERS") && !report.contains("finding:"), "{report}");
    // The schedule ran: faults were applied, not all skipped.
    let applied: usize = report
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("kind"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().rev().nth(4)?.parse::<usize>().ok())
        .sum();
    assert!(applied >= 8, "only {applied} faults were applied in 3 minutes:\n{report}");
}
