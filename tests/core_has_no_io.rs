//! Architecture invariant: the simulation core, the controllers and the GA
//! do no I/O. None of them depends (even indirectly) on ros2-client, rustdds
//! or mcap, and their sources use no files, sockets, threads, clocks,
//! environment or printing.

use std::collections::{HashMap, HashSet};
use std::process::Command;

const PURE_CRATES: [&str; 3] = ["kilobot_sim_node", "kilobot_controller_node", "ga_node"];
const FORBIDDEN_DEPS: [&str; 3] = ["ros2-client", "rustdds", "mcap"];
const FORBIDDEN_CODE: [&str; 9] =
    ["std::fs", "std::net", "std::thread", "std::time", "std::env", "std::io", "println!", "eprintln!", "std::process"];

/// Names of every normal (non-dev, non-build) dependency reachable from `root`.
fn normal_deps(root: &str) -> HashSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--manifest-path",
            concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"),
        ])
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: HashMap<&str, &str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let nodes: HashMap<&str, &serde_json::Value> =
        meta["resolve"]["nodes"].as_array().unwrap().iter().map(|n| (n["id"].as_str().unwrap(), n)).collect();
    let start = names.iter().find(|(_, n)| **n == root).map(|(id, _)| *id).expect("crate in workspace");
    let (mut seen, mut stack) = (HashSet::new(), vec![start]);
    while let Some(id) = stack.pop() {
        for dep in nodes[id]["deps"].as_array().unwrap() {
            let normal = dep["dep_kinds"].as_array().unwrap().iter().any(|k| k["kind"].is_null());
            let dep_id = dep["pkg"].as_str().unwrap();
            if normal && seen.insert(names[dep_id].to_string()) {
                stack.push(dep_id);
            }
        }
    }
    seen
}

#[test]
fn pure_crates_depend_on_no_middleware_or_recording() {
    for krate in PURE_CRATES {
        let deps = normal_deps(krate);
        assert!(deps.contains("serde"), "{krate}: the dependency walk found nothing, so it proves nothing");
        for bad in FORBIDDEN_DEPS {
            assert!(!deps.contains(bad), "{krate} depends on {bad}");
        }
    }
}

#[test]
fn pure_crates_use_no_io_in_their_sources() {
    for krate in PURE_CRATES {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(krate).join("src");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            // Unit tests at the bottom of a file may use anything.
            let code = text.split("#[cfg(test)]").next().unwrap();
            for bad in FORBIDDEN_CODE {
                assert!(!code.contains(bad), "{} uses {bad}", path.display());
            }
            checked += 1;
        }
        assert!(checked > 0, "no sources found in {}", dir.display());
    }
}
