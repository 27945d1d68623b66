//! The docs stay true: every repository path a Markdown file names exists;
//! every `--flag` README.md and CONTROLLERS.md show is one the command's
//! `--help` lists; every "MODEL.md §n" cited anywhere is a section of
//! docs/MODEL.md; and no file of the project speaks of how it was made
//! (work periods, issue numbers, notes to whoever comes next) instead of
//! what it is.
//!
//! Each check is a function over text, so the unit tests at the bottom can
//! feed it a bad example and see it fail.

mod graph;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The project's own tracked files (the vendored crates are upstream's
/// text; the fuzzers' inputs are bytes, mutated text at best).
fn tracked() -> Vec<PathBuf> {
    let o = Command::new("git").args(["ls-files", "-z"]).current_dir(root()).output().expect("git runs");
    assert!(o.status.success(), "git ls-files failed: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout)
        .unwrap()
        .split('\0')
        .filter(|p| {
            !p.is_empty()
                && ![
                    "vendor/rustdds/",
                    "vendor/ros2-client/",
                    "vendor/mcap/",
                    "vendor/foxglove/",
                    "vendor/kilombo/src/",
                    "fuzz/seeds/",
                    "fuzz/corpus/",
                    "fuzz/regressions/",
                ]
                .iter()
                .any(|v| p.starts_with(v))
        })
        .map(PathBuf::from)
        .filter(|p| root().join(p).is_file())
        .collect()
}

fn text_of(path: &Path) -> Option<String> {
    std::fs::read_to_string(root().join(path)).ok()
}

// ---------------------------------------------------------------- words

/// Phrases that describe how the project was made rather than what it is.
/// Spelled in pieces so that this file does not trip its own check.
fn diary_phrases() -> Vec<String> {
    [["sess", "ion"], ["open fin", "ding"], ["next wor", "ker"], ["work per", "iod"], ["(iss", "ue:"], ["iss", "ue #"]]
        .iter()
        .map(|p| p.concat())
        .collect()
}

/// The lines of `text` that use a diary phrase, as "line: phrase".
fn diary_lines(text: &str) -> Vec<String> {
    let phrases = diary_phrases();
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let lower = line.to_lowercase();
        for p in &phrases {
            // Zenoh's "session" (`zenoh::Session`, `ZENOH_SESSION_CONFIG_URI`) is its API's word.
            let zenohs = p.starts_with("sess") && lower.contains("zenoh");
            if lower.contains(p.as_str()) && !zenohs {
                found.push(format!("{}: '{p}' in: {}", n + 1, line.trim()));
            }
        }
        // An issue or pull request cited by number: "#12", not "#[", "#!",
        // "PKCS #7" or a colour such as "#202020".
        let bytes = line.as_bytes();
        for (i, _) in line.match_indices('#') {
            let digits = bytes[i + 1..].iter().take_while(|b| b.is_ascii_digit()).count();
            let after = bytes.get(i + 1 + digits).copied().unwrap_or(b' ');
            let before = line[..i].trim_end();
            let cited = (1..=3).contains(&digits) && !after.is_ascii_alphanumeric() && !before.ends_with("PKCS");
            if cited && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
                found.push(format!("{}: '#{}' in: {}", n + 1, &line[i + 1..i + 1 + digits], line.trim()));
            }
        }
    }
    found
}

#[test]
fn no_file_tells_how_the_project_was_made() {
    let mut bad = Vec::new();
    for path in tracked() {
        if path == Path::new("tests/docs.rs") {
            continue;
        }
        let prose =
            path.extension().is_none_or(|e| !["svg", "json", "csv", "png", "gif"].contains(&e.to_str().unwrap()));
        // A patch's own words are its header; the diff below it is upstream's code.
        let ours = |text: String| match text.find("\ndiff --git ") {
            Some(end) if path.extension().is_some_and(|e| e == "patch") => text[..end].to_string(),
            _ => text,
        };
        if let (true, Some(text)) = (prose, text_of(&path).map(ours)) {
            bad.extend(diary_lines(&text).into_iter().map(|l| format!("{}:{l}", path.display())));
        }
    }
    assert!(bad.is_empty(), "say what the project is, not how it was made:\n{}", bad.join("\n"));
}

// ---------------------------------------------------------------- paths

/// Candidate repository paths in Markdown: the targets of links and the
/// contents of backtick spans that look like a path (no spaces, a `/` or a
/// known file name), each with whether it is a link (relative to the file).
fn named_paths(markdown: &str) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let mut in_fence = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            continue;
        }
        let mut rest = line;
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            out.push((after[..j].to_string(), true));
            rest = &after[j..];
        }
        let spans: Vec<&str> = line.split('`').collect();
        for (k, span) in spans.iter().enumerate() {
            if k % 2 == 1 && k + 1 < spans.len() {
                out.push((span.to_string(), false));
            }
        }
    }
    out
}

/// The path a candidate names, if it is one of this repository's: a
/// relative path of plain characters whose first part is a top-level
/// entry of the repository. Line numbers (`file.rs:12`) and anchors are cut.
fn as_repository_path(candidate: &str, top: &BTreeSet<String>) -> Option<String> {
    let c = candidate.split('#').next().unwrap();
    let c = match c.rsplit_once(':') {
        Some((p, n)) if n.chars().all(|ch| ch.is_ascii_digit()) => p,
        _ => c,
    };
    let plain = |ch: char| ch.is_ascii_alphanumeric() || "_./-".contains(ch);
    if c.is_empty() || !c.chars().all(plain) || c.contains("://") || c.starts_with('/') {
        return None;
    }
    let first = c.trim_start_matches("./").split('/').next().unwrap();
    // A file has an extension, a folder ends with `/`: `msg/LightReading`
    // is a message type, not a path.
    let last = c.trim_end_matches('/').rsplit('/').next().unwrap();
    let looks_like_path = c.ends_with('/') || last.contains('.');
    (top.contains(first) && looks_like_path).then(|| c.to_string())
}

fn top_level(files: &[PathBuf]) -> BTreeSet<String> {
    files.iter().filter_map(|p| p.components().next()).map(|c| c.as_os_str().to_string_lossy().into_owned()).collect()
}

/// Paths named in `markdown` (a file in folder `dir`) that exist nowhere.
fn missing_paths(markdown: &str, dir: &Path, top: &BTreeSet<String>, exists: &dyn Fn(&Path) -> bool) -> Vec<String> {
    let mut missing = Vec::new();
    for (candidate, link) in named_paths(markdown) {
        if link && (candidate.starts_with("http") || candidate.starts_with('#')) {
            continue;
        }
        let relative = dir.join(candidate.split('#').next().unwrap());
        let from_root = as_repository_path(&candidate, top);
        let found = match (link, from_root) {
            (true, _) => exists(&normalise(&relative)),
            (false, Some(p)) => exists(Path::new(p.trim_start_matches("./"))) || exists(&normalise(&dir.join(&p))),
            (false, None) => true,
        };
        if !found {
            missing.push(candidate);
        }
    }
    missing
}

/// `a/b/../c` as `a/c`.
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

#[test]
fn every_path_a_markdown_file_names_exists() {
    let files = tracked();
    let mut top = top_level(&files);
    top.insert("vendor".into());
    let exists = |p: &Path| root().join(p).exists();
    let mut bad = Vec::new();
    for path in files.iter().filter(|p| p.extension().is_some_and(|e| e == "md")) {
        let text = text_of(path).unwrap();
        let dir = path.parent().unwrap_or(Path::new(""));
        for m in missing_paths(&text, dir, &top, &exists) {
            bad.push(format!("{}: names `{m}`, which does not exist", path.display()));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

// ---------------------------------------------------------------- flags

/// Our commands, as a shell line starts them.
const COMMANDS: [&str; 5] =
    ["kilobots", "kilobot_sim_node", "kilobot_controller_node", "ga_node", "kilobot_rule_controller"];

/// The `--flags` of `words` up to the end of the command (a comment, a
/// pipe, a `;` or `&&`) or to `--ros-args` (what follows is the ROS 2
/// arguments every node takes, which clap never sees), without their `=value`.
fn flags_of<'a>(words: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut flags = Vec::new();
    for w in words {
        if w.starts_with('#') || ["|", "||", "&&", ";", "&", "--ros-args"].contains(&w) {
            break;
        }
        if let Some(f) = w.strip_prefix("--") {
            let name: String = f.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
            if !name.is_empty() {
                flags.push(format!("--{name}"));
            }
        }
    }
    flags
}

/// A shell line of one of our commands: (the command and its subcommand
/// words, its flags). `cargo run --release --` counts as `kilobots`.
fn command_line(line: &str) -> Option<(Vec<String>, Vec<String>)> {
    let line = line.trim().trim_start_matches("$ ");
    let line =
        line.strip_prefix("cargo run --release -- ").map(|l| format!("kilobots {l}")).unwrap_or(line.to_string());
    let mut words = line.split_whitespace().skip_while(|w| w.contains('=') && !w.starts_with("--"));
    let first = words.next()?;
    let name = first.rsplit('/').next().unwrap();
    if !COMMANDS.contains(&name) {
        return None;
    }
    let words: Vec<&str> = words.collect();
    let sub: Vec<String> = words
        .iter()
        .take_while(|w| w.chars().all(|c| c.is_ascii_lowercase() || c == '-') && !w.starts_with('-'))
        .take(2)
        .map(|w| w.to_string())
        .collect();
    Some((std::iter::once(name.to_string()).chain(sub).collect(), flags_of(words.into_iter())))
}

/// The flags shown in Markdown: those of command lines in code blocks and
/// code spans, each with its command, and the loose ones of spans that
/// start with a flag (checked against every command's help).
fn shown_flags(markdown: &str) -> (Vec<(Vec<String>, String)>, Vec<String>) {
    let (mut by_command, mut loose) = (Vec::new(), Vec::new());
    let mut in_fence = false;
    let add_line = |l: &str, by_command: &mut Vec<(Vec<String>, String)>| {
        if let Some((cmd, flags)) = command_line(l) {
            by_command.extend(flags.into_iter().map(|f| (cmd.clone(), f)));
        }
    };
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence || line.starts_with("    ") {
            add_line(line, &mut by_command);
            continue;
        }
        let spans: Vec<&str> = line.split('`').collect();
        for (k, span) in spans.iter().enumerate() {
            if k % 2 == 0 || k + 1 >= spans.len() {
                continue;
            }
            if span.starts_with("--") {
                loose.extend(flags_of(span.split_whitespace()));
            } else {
                add_line(span, &mut by_command);
            }
        }
    }
    (by_command, loose)
}

/// `--help` of a command and subcommand words, falling back to fewer words
/// when the last is an argument rather than a subcommand.
fn help(cmd: &[String]) -> String {
    let bin = |name: &str| {
        if name == "kilobots" { PathBuf::from(env!("CARGO_BIN_EXE_kilobots")) } else { graph::bin_dir().join(name) }
    };
    for n in (1..=cmd.len()).rev() {
        let o = Command::new(bin(&cmd[0])).args(&cmd[1..n]).arg("--help").output().expect("the command runs");
        if o.status.success() {
            return String::from_utf8_lossy(&o.stdout).into_owned();
        }
    }
    panic!("{} --help fails", cmd.join(" "));
}

/// Whether a help text lists `flag` (as `--flag` followed by a space,
/// `=`, `<`, a comma or the end of a line).
fn lists(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(i, _)| {
        let next = help[i + flag.len()..].chars().next();
        next.is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '-'))
    })
}

#[test]
fn every_flag_readme_and_controllers_show_is_in_the_commands_help() {
    let mut bad = Vec::new();
    let mut all_help = String::new();
    for name in COMMANDS {
        all_help += &help(&[name.to_string()]);
    }
    let subcommands =
        ["evolve", "evaluate", "reproduce", "plot", "compare", "presets", "inspect", "replay", "sweep", "merge"];
    for s in subcommands {
        all_help += &help(&["kilobots".into(), s.into()]);
    }
    for s in ["create-keystore", "create-enclave"] {
        all_help += &help(&["kilobots".into(), "security".into(), s.into()]);
    }
    all_help += &help(&["kilobots".into(), "export".into(), "kilolib".into()]);
    for doc in ["README.md", "CONTROLLERS.md"] {
        let text = text_of(Path::new(doc)).unwrap();
        let (by_command, loose) = shown_flags(&text);
        assert!(!by_command.is_empty(), "{doc}: no command line found; is the parser broken?");
        let mut helps = std::collections::BTreeMap::new();
        for (cmd, flag) in by_command {
            if flag == "--help" {
                continue;
            }
            let h: &String = helps.entry(cmd.clone()).or_insert_with(|| help(&cmd));
            if !lists(h, &flag) {
                bad.push(format!("{doc}: `{} {flag}`: not in `{} --help`", cmd.join(" "), cmd.join(" ")));
            }
        }
        for flag in loose {
            if !lists(&all_help, &flag) {
                bad.push(format!("{doc}: `{flag}` is in no command's --help"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

// ---------------------------------------------------------------- MODEL.md sections

/// The numbers n of the `## n.` headings of MODEL.md.
fn model_sections(model: &str) -> BTreeSet<u32> {
    model
        .lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|h| h.split('.').next()?.trim().parse().ok())
        .collect()
}

/// Every section number cited as `§n` in `text`.
fn cited_sections(text: &str) -> Vec<u32> {
    text.match_indices('§')
        .filter_map(|(i, s)| {
            let digits: String = text[i + s.len()..].chars().take_while(|c| c.is_ascii_digit()).collect();
            digits.parse().ok()
        })
        .collect()
}

#[test]
fn every_model_section_cited_exists() {
    let model = text_of(Path::new("docs/MODEL.md")).expect("docs/MODEL.md exists");
    let sections = model_sections(&model);
    assert!(sections.len() >= 10, "docs/MODEL.md has numbered sections ({sections:?})");
    let mut bad = Vec::new();
    let mut cited = 0;
    for path in tracked() {
        let Some(text) = text_of(&path) else { continue };
        for n in cited_sections(&text) {
            cited += 1;
            if !sections.contains(&n) {
                bad.push(format!("{}: cites MODEL.md §{n}, which does not exist", path.display()));
            }
        }
    }
    assert!(cited > 50, "only {cited} citations of MODEL.md found");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn readme_links_the_model() {
    let readme = text_of(Path::new("README.md")).unwrap();
    assert!(readme.contains("](docs/MODEL.md)"), "README.md links docs/MODEL.md");
}

// ---------------------------------------------------------------- the checks, checked

mod the_checks_catch {
    use super::*;

    #[test]
    fn a_diary_line_and_an_issue_number() {
        let diary = ["sess", "ion"].concat();
        let text = format!("fine\nmeasured in {diary} 4\nsee {}12 and PKCS #7 and #[test]\na Zenoh {diary}\n", '#');
        let found = diary_lines(&text);
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(found[0].starts_with("2:") && found[1].starts_with("3:"), "{found:?}");
    }

    #[test]
    fn a_path_that_does_not_exist() {
        let top: BTreeSet<String> = ["crates".into(), "docs".into(), "README.md".into()].into();
        let exists = |p: &Path| p == Path::new("crates/a.rs") || p == Path::new("docs/MODEL.md");
        let md = "see `crates/a.rs:12`, `crates/b.rs`, `results/x/`, `crates/Type`, [m](MODEL.md), [n](gone.md), `cargo test`\n";
        assert_eq!(missing_paths(md, Path::new("docs"), &top, &exists), ["gone.md", "crates/b.rs"]);
    }

    #[test]
    fn a_flag_and_its_command() {
        let md = "```sh\nkilobots evolve exp1a --setting N --jobs=2   # --not-a-flag\ncargo test --release\n```\n\
                  Use `--record none|final` or `ga_node --resume DIR --ros-args --enclave /e`.\n";
        let (by_command, loose) = shown_flags(md);
        let pairs: Vec<(String, String)> = by_command.into_iter().map(|(c, f)| (c.join(" "), f)).collect();
        assert_eq!(
            pairs,
            [
                ("kilobots evolve".into(), "--setting".into()),
                ("kilobots evolve".into(), "--jobs".into()),
                ("ga_node".into(), "--resume".into())
            ]
        );
        assert_eq!(loose, ["--record"]);
        assert!(lists("  --jobs <N>  jobs\n", "--jobs") && !lists("  --jobs-max <N>\n", "--jobs"));
    }

    #[test]
    fn a_section_that_does_not_exist() {
        let sections = model_sections("# M\n## 1. A\n## 2. B\n### 2.1 not a section\n");
        assert_eq!(sections, [1, 2].into());
        assert_eq!(cited_sections("MODEL.md §2 to §4, and §10."), [2, 4, 10]);
    }
}
