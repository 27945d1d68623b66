//! Tidy: the layering of the workspace, checked (as rust-analyzer's tidy
//! test does). Each layer may depend only on what its allow-list names
//! (DDS only in `kilobot_ros`, the nodes and `kilobot_msgs`; MCAP only in
//! `kilobot_bag`; the Foxglove SDK only in `kilobot_live`; no threads, I/O or middleware in the core); the core's
//! sources use no files, sockets, threads, clocks, environment or printing
//! (a scan of tokens that sees grouped `use std::{...}` and skips only
//! `#[cfg(test)] mod` bodies); every Rust file opens with a `//!` line; and
//! no ROS message type is spelled as a string outside `msg/`.
//!
//! Its own unit tests (at the bottom) feed it the three holes the old check
//! had, and show that each now fails it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The simulation core: pure computation.
const CORE: [&str; 3] = ["kilobot_sim", "kilobot_controller", "kilobot_ga"];

/// The direct (normal) dependencies each core crate may have.
fn core_allowed(krate: &str) -> &'static [&'static str] {
    match krate {
        "kilobot_controller" => &["serde", "thiserror"],
        "kilobot_ga" => &["nalgebra", "rand", "rand_pcg", "rand_distr", "serde", "thiserror"],
        "kilobot_sim" => &["kilobot_controller", "rapier2d", "rand", "rand_pcg", "rand_distr", "serde", "thiserror"],
        _ => &[],
    }
}

/// Crates the core may not reach even indirectly: middleware, recording,
/// threads, terminals, plotting, config formats.
const NEVER_IN_CORE: [&str; 14] = [
    "ros2-client",
    "rustdds",
    "mcap",
    "rayon",
    "rayon-core",
    "crossbeam-channel",
    "tokio",
    "mio",
    "ctrlc",
    "clap",
    "indicatif",
    "plotters",
    "serde_yaml",
    "serde_json",
];

/// Which workspace packages may depend directly on a crate of a guarded kind.
fn allowed_users(dep: &str) -> Option<&'static [&'static str]> {
    match dep {
        // kilobot_chaos: the hostile peer and the observer of its graph.
        "ros2-client" => Some(&["kilobot_ros", "kilobot_msgs", "kilobot_controller_node", "kilobots", "kilobot_chaos"]),
        // kilobot_fuzz: rustdds's network parsers, for the fuzzers.
        "rustdds" => Some(&["kilobot_ros", "kilobot_msgs", "kilobot_controller_node", "kilobots", "kilobot_fuzz"]),
        // The Zenoh middleware's session and router (the rest through ros2-client).
        "zenoh" => Some(&["kilobot_ros"]),
        "mcap" => Some(&["kilobot_bag"]),
        "plotters" => Some(&["kilobot_report"]),
        // kilobot_fuzz: the SDK's parser of client messages, for the fuzzers.
        "foxglove" => Some(&["kilobot_live", "kilobot_fuzz"]),
        _ => None,
    }
}

/// What the core's sources may not name.
const FORBIDDEN_PATHS: [&str; 7] = ["fs", "net", "thread", "time", "env", "io", "process"];
const FORBIDDEN_MACROS: [&str; 5] = ["print", "println", "eprint", "eprintln", "dbg"];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A workspace package as `cargo metadata` describes it.
struct Package {
    name: String,
    dir: PathBuf,
    /// Direct dependencies: (name, kind: None for normal, Some("dev"/"build")).
    deps: Vec<(String, Option<String>)>,
}

/// The workspace packages, and each package's normal dependencies reachable from it.
/// For each package, the names of the crates it reaches.
type Reach = BTreeMap<String, BTreeSet<String>>;

fn metadata() -> (Vec<Package>, Reach) {
    let (packages, reach, _) = metadata_with_tests();
    (packages, reach)
}

/// As [`metadata`], plus what building each package's tests reaches (its
/// dev-dependencies too).
fn metadata_with_tests() -> (Vec<Package>, Reach, Reach) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--manifest-path"])
        .arg(root().join("Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let members: BTreeSet<&str> =
        meta["workspace_members"].as_array().unwrap().iter().map(|m| m.as_str().unwrap()).collect();
    let names: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let packages = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| members.contains(p["id"].as_str().unwrap()))
        .map(|p| Package {
            name: p["name"].as_str().unwrap().to_string(),
            dir: Path::new(p["manifest_path"].as_str().unwrap()).parent().unwrap().to_path_buf(),
            deps: p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| (d["name"].as_str().unwrap().to_string(), d["kind"].as_str().map(String::from)))
                .collect(),
        })
        .collect();
    let nodes: BTreeMap<&str, &serde_json::Value> =
        meta["resolve"]["nodes"].as_array().unwrap().iter().map(|n| (n["id"].as_str().unwrap(), n)).collect();
    // Everything reachable from `id` by normal dependencies, and by dev
    // dependencies at the first step when `tests` is set.
    let walk = |id: &str, tests: bool| {
        let (mut seen, mut stack) = (BTreeSet::new(), vec![(id, true)]);
        while let Some((id, first)) = stack.pop() {
            for dep in nodes[id]["deps"].as_array().unwrap() {
                let kinds = dep["dep_kinds"].as_array().unwrap();
                let normal = kinds.iter().any(|k| k["kind"].is_null());
                let dev = first && tests && kinds.iter().any(|k| k["kind"] == "dev");
                let dep_id = dep["pkg"].as_str().unwrap();
                if (normal || dev) && seen.insert(names[dep_id].to_string()) {
                    stack.push((dep_id, false));
                }
            }
        }
        seen
    };
    let reach = members.iter().map(|id| (names[id].to_string(), walk(id, false))).collect();
    let with_tests = members.iter().map(|id| (names[id].to_string(), walk(id, true))).collect();
    (packages, reach, with_tests)
}

/// Layering violations of one package, given its direct dependencies and
/// everything it reaches.
fn dependency_violations(krate: &str, direct: &[(String, Option<String>)], reaches: &BTreeSet<String>) -> Vec<String> {
    let mut bad = Vec::new();
    let normal = || direct.iter().filter(|(_, kind)| kind.is_none()).map(|(n, _)| n.as_str());
    if CORE.contains(&krate) {
        for dep in normal().filter(|d| !core_allowed(krate).contains(d)) {
            bad.push(format!("{krate}: the core may not depend on {dep} (allowed: {:?})", core_allowed(krate)));
        }
        for never in NEVER_IN_CORE.iter().filter(|n| reaches.contains(**n)) {
            bad.push(format!("{krate}: reaches {never}, which the core must never pull in"));
        }
    }
    for (dep, _) in direct {
        if let Some(users) = allowed_users(dep)
            && !users.contains(&krate)
        {
            bad.push(format!("{krate}: may not depend on {dep} (only {users:?} may)"));
        }
    }
    bad
}

/// The source with comments, string and char literals blanked out (their
/// lengths kept), and the bodies of `#[cfg(test)] mod NAME { ... }` removed.
fn code_only(src: &str) -> String {
    strip_test_modules(&scan(src).0)
}

/// Splits a source into its code (comments and literals blanked) and the
/// contents of its string literals.
fn scan(src: &str) -> (String, Vec<String>) {
    let b = src.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut literals = Vec::new();
    let blank = |out: &mut Vec<u8>, n: usize| out.extend(std::iter::repeat_n(b' ', n));
    let mut i = 0;
    while i < b.len() {
        if !src.is_char_boundary(i) {
            out.push(b[i]);
            i += 1;
            continue;
        }
        let rest = &src[i..];
        if rest.starts_with("//") {
            let end = rest.find('\n').map_or(b.len(), |e| i + e);
            blank(&mut out, end - i);
            i = end;
        } else if rest.starts_with("/*") {
            let (mut depth, mut j) = (0, i);
            while j < b.len() {
                if src[j..].starts_with("/*") {
                    depth += 1;
                    j += 2;
                } else if src[j..].starts_with("*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, j - i);
            i = j;
        } else if let Some((len, body)) = raw_string(rest) {
            literals.push(body.to_string());
            blank(&mut out, len);
            i += len;
        } else if b[i] == b'"' || rest.starts_with("b\"") {
            let start = i + if b[i] == b'b' { 2 } else { 1 };
            let mut j = start;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            let end = j.min(b.len());
            literals.push(String::from_utf8_lossy(&b[start..end]).into_owned());
            blank(&mut out, (end + 1).min(b.len()) - i);
            i = end + 1;
        } else if let Some(len) = (b[i] == b'\'').then(|| char_literal_len(rest)).flatten() {
            blank(&mut out, len);
            i += len;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    (String::from_utf8(out).expect("blanking keeps UTF-8 boundaries of code"), literals)
}

/// A raw string literal (`r"..."`, `r#"..."#`, `br"..."`) at the start of
/// `s`: its whole length and its contents.
fn raw_string(s: &str) -> Option<(usize, &str)> {
    let body = s.strip_prefix("br").or_else(|| s.strip_prefix('r'))?;
    let hashes = body.len() - body.trim_start_matches('#').len();
    let after = body[hashes..].strip_prefix('"')?;
    let close = format!("\"{}", "#".repeat(hashes));
    let end = after.find(&close)?;
    Some((s.len() - after.len() + end + close.len(), &after[..end]))
}

/// The length of a char literal at the start of `s` (not a lifetime).
fn char_literal_len(s: &str) -> Option<usize> {
    let mut chars = s.char_indices().skip(1);
    let (_, c) = chars.next()?;
    if c == '\\' {
        return s[2..].find('\'').map(|e| e + 3);
    }
    let (j, close) = chars.next()?;
    (close == '\'').then_some(j + 1)
}

/// `code` without the bodies of `#[cfg(test)]` modules (only modules:
/// a `#[cfg(test)]` function or impl stays and is checked).
fn strip_test_modules(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at + "#[cfg(test)]".len()..];
        let item = after.trim_start();
        let is_mod = item.strip_prefix("pub ").unwrap_or(item).trim_start().starts_with("mod ");
        match (is_mod, item.find('{')) {
            (true, Some(open)) => {
                let body = &item[open..];
                let mut depth = 0;
                let mut end = body.len();
                for (k, c) in body.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = k + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                rest = &body[end..];
            }
            _ => {
                out.push_str("#[cfg(test)]");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// I/O the core may not do, found in `src`: `std::fs`, grouped
/// `use std::{fs as x}`, `print!`, `dbg!` ...
fn io_violations(src: &str) -> Vec<String> {
    let code = code_only(src);
    // One token stream: whitespace around `::`, braces and commas removed.
    let mut compact = String::with_capacity(code.len());
    for token in code.split_whitespace() {
        let glue = compact.ends_with("::")
            || compact.ends_with('{')
            || compact.ends_with(',')
            || token.starts_with("::")
            || token.starts_with('{')
            || token.starts_with('}')
            || token.starts_with(',');
        if !compact.is_empty() && !glue {
            compact.push(' ');
        }
        compact.push_str(token);
    }
    let mut bad = Vec::new();
    for name in FORBIDDEN_PATHS {
        let direct = format!("std::{name}");
        let starts_path = |at: usize| {
            let next = compact[at + direct.len()..].chars().next();
            next.is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
        };
        if compact.match_indices(&direct).any(|(at, _)| starts_path(at)) {
            bad.push(format!("uses std::{name}"));
        }
    }
    // Grouped imports: `std::{a, b::c, fs as x}`, nested groups too.
    for (at, _) in compact.match_indices("std::{") {
        let group = &compact[at + "std::".len()..];
        let mut depth = 0;
        let mut end = group.len();
        for (k, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k;
                        break;
                    }
                }
                _ => {}
            }
        }
        for item in group[1..end].split([',', '{']) {
            let first = item.trim().split("::").next().unwrap_or("").split_whitespace().next().unwrap_or("");
            if FORBIDDEN_PATHS.contains(&first) {
                bad.push(format!("uses std::{first} in a grouped import"));
            }
        }
    }
    for m in FORBIDDEN_MACROS {
        let call = format!("{m}!");
        let is_call = |at: usize| {
            at == 0 || {
                let prev = compact[..at].chars().next_back().unwrap();
                !(prev.is_alphanumeric() || prev == '_')
            }
        };
        if compact.match_indices(&call).any(|(at, _)| is_call(at)) {
            bad.push(format!("calls {m}!"));
        }
    }
    bad
}

/// String literals in `src` that spell a ROS type (`pkg/msg/Type`,
/// `pkg/srv/Type`) or a message package (`*_msgs`).
fn type_literals(src: &str) -> Vec<String> {
    let lower = |s: &str| s.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    scan(src)
        .1
        .into_iter()
        .filter(|lit| {
            let is_type = kilobot_msgs::package_and_name(lit).is_some_and(|(pkg, _)| lower(pkg));
            is_type || (lit.ends_with("_msgs") && lower(lit))
        })
        .collect()
}

/// Every `.rs` file of the workspace, outside `target/` and `vendor/`
/// (other projects' code, kept as published plus its documented patch).
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy();
        if path.is_dir() {
            if name != "target" && name != "vendor" && !name.starts_with('.') {
                rust_files(&path, out);
            }
        } else if name.ends_with(".rs") {
            out.push(path);
        }
    }
}

#[test]
fn each_layer_depends_only_on_its_allow_list() {
    let (packages, reach) = metadata();
    assert!(packages.len() >= 12, "the metadata walk found {} packages", packages.len());
    assert!(reach["kilobot_sim"].contains("rapier2d"), "the dependency walk found nothing, so it proves nothing");
    let mut bad = Vec::new();
    for p in &packages {
        bad.extend(dependency_violations(&p.name, &p.deps, &reach[&p.name]));
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn testing_the_core_builds_neither_plotting_nor_dds() {
    let (_, _, with_tests) = metadata_with_tests();
    for krate in CORE.iter().chain(&["kilobot_evolve"]) {
        let reached = &with_tests[*krate];
        assert!(reached.contains("serde"), "{krate}: the walk found nothing");
        for heavy in ["plotters", "ros2-client", "rustdds", "mcap"] {
            assert!(!reached.contains(heavy), "`cargo test -p {krate}` builds {heavy}");
        }
    }
}

#[test]
fn the_core_does_no_io() {
    let (packages, _) = metadata();
    let mut checked = 0;
    for p in packages.iter().filter(|p| CORE.contains(&p.name.as_str())) {
        let mut files = Vec::new();
        rust_files(&p.dir.join("src"), &mut files);
        for f in files {
            let bad = io_violations(&std::fs::read_to_string(&f).unwrap());
            assert!(bad.is_empty(), "{}: {}", f.display(), bad.join(", "));
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} core files found");
}

#[test]
fn every_rust_file_says_what_it_is() {
    let mut files = Vec::new();
    rust_files(root(), &mut files);
    assert!(files.len() > 50, "only {} files found", files.len());
    let silent: Vec<String> = files
        .iter()
        .filter(|f| !std::fs::read_to_string(f).unwrap().trim_start().starts_with("//!"))
        .map(|f| f.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(silent.is_empty(), "files without a //! header: {silent:?}");
}

#[test]
fn no_message_type_is_spelled_out_of_msg() {
    let mut files = Vec::new();
    rust_files(root(), &mut files);
    let msg = root().join("msg");
    let me = root().join("tests/tidy.rs");
    let mut bad = Vec::new();
    for f in files.iter().filter(|f| !f.starts_with(&msg) && **f != me) {
        for lit in type_literals(&std::fs::read_to_string(f).unwrap()) {
            bad.push(format!("{}: \"{lit}\"", f.strip_prefix(root()).unwrap().display()));
        }
    }
    assert!(bad.is_empty(), "use the wire types' ROS_TYPE (kilobot_msgs) instead:\n{}", bad.join("\n"));
}

mod the_checks_catch {
    use super::*;

    #[test]
    fn a_grouped_std_import() {
        let src = "//! light\nuse std::{fs as _x};\npub fn f() {}\n";
        assert_eq!(io_violations(src), vec!["uses std::fs in a grouped import"]);
        assert!(!io_violations("use std::{collections::HashMap, io::{self, Write}};").is_empty());
        assert!(!io_violations("fn f() { std :: thread :: sleep(d) }").is_empty());
        assert!(io_violations("use std::{collections::HashMap, f64::consts::PI};").is_empty());
        assert!(io_violations("use std::fmt; // std::fs in a comment\nconst S: &str = \"std::fs\";").is_empty());
    }

    #[test]
    fn printing_after_a_cfg_test_item_that_is_not_a_module() {
        let src = "//! config\n#[cfg(test)]\npub(crate) fn paper() {}\n\npub fn f() { println!(\"x\"); }\n";
        assert_eq!(io_violations(src), vec!["calls println!"]);
        let in_tests = "pub fn f() {}\n#[cfg(test)]\nmod tests {\n    fn g() { println!(\"{}\", '}'); }\n}\n";
        assert!(io_violations(in_tests).is_empty(), "{:?}", io_violations(in_tests));
        assert!(!io_violations("#[cfg(test)]\nmod tests {}\nfn h() { dbg!(1); }").is_empty());
        assert!(io_violations("fn eprintln_count() -> usize { 0 }").is_empty());
    }

    #[test]
    fn rayon_as_a_core_dependency() {
        let deps = |names: &[&str]| names.iter().map(|n| (n.to_string(), None)).collect::<Vec<_>>();
        let reach = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<BTreeSet<_>>();
        let ok = deps(core_allowed("kilobot_sim"));
        assert!(dependency_violations("kilobot_sim", &ok, &reach(&["rapier2d", "serde"])).is_empty());
        let mut with_rayon = ok.clone();
        with_rayon.push(("rayon".into(), None));
        let bad = dependency_violations("kilobot_sim", &with_rayon, &reach(&["rapier2d", "rayon", "rayon-core"]));
        assert_eq!(bad.len(), 3, "{bad:?}");
        assert!(bad[0].contains("may not depend on rayon"), "{bad:?}");
        let indirect = dependency_violations("kilobot_ga", &deps(core_allowed("kilobot_ga")), &reach(&["mcap"]));
        assert!(indirect[0].contains("reaches mcap"), "{indirect:?}");
        let dds = dependency_violations("kilobot_report", &deps(&["rustdds"]), &reach(&[]));
        assert!(dds[0].contains("may not depend on rustdds"), "{dds:?}");
        let dev_ok = vec![("proptest".to_string(), Some("dev".to_string()))];
        assert!(
            dependency_violations("kilobot_ga", &[deps(core_allowed("kilobot_ga")), dev_ok].concat(), &reach(&[]))
                .is_empty()
        );
    }

    #[test]
    fn a_message_type_as_a_string() {
        assert_eq!(type_literals(r#"let t = "kilobot_msgs/msg/Lights";"#), vec!["kilobot_msgs/msg/Lights"]);
        assert_eq!(type_literals(r#"MessageTypeName::new("kilobot_msgs", ty)"#), vec!["kilobot_msgs"]);
        assert!(type_literals(r#"let p = "results/exp1a"; let q = "/kilobots/poses";"#).is_empty());
    }
}

/// colcon builds each node package apart; resolved with the same features
/// for every crate they share, the packages reuse each other's build when
/// their target folders are linked (README, "In a ROS 2 workspace").
#[test]
fn the_node_packages_resolve_every_dependency_alike() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let resolved = |package: &str| -> BTreeSet<String> {
        let out = Command::new(&cargo)
            .args(["tree", "-q", "-p", package, "-e", "normal,build", "-f", "{p} {f}", "--prefix", "none"])
            .args(["--no-dedupe", "--manifest-path"])
            .arg(root().join("Cargo.toml"))
            .output()
            .expect("cargo tree runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let own = format!("{package} v");
        String::from_utf8_lossy(&out.stdout).lines().filter(|l| !l.starts_with(&own)).map(String::from).collect()
    };
    let sim = resolved("kilobot_sim_node");
    for package in ["kilobot_controller_node", "ga_node"] {
        let other = resolved(package);
        let differ: Vec<&String> = sim.symmetric_difference(&other).collect();
        assert!(differ.is_empty(), "kilobot_sim_node and {package} resolve these differently: {differ:#?}");
    }
}
