//! A run as many jobs, as on a cluster: `kilobots evolve --trial-slice I/N`
//! runs a share of the trials (a killed slice resumes as a whole run does),
//! and `kilobots merge` joins the slices' folders into what the single run
//! writes, byte for byte (generations.csv, populations, figures, report,
//! bag); parts that overlap, miss a trial, are unfinished or of another
//! config are refused in one line with exit 2; and `kilobots sweep`'s
//! scripts run a sweep under GNU parallel and under a real Slurm (one task
//! requeued mid-run) to the single run's bytes.

mod graph;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Two settings, three trials each, on 20 robots.
const RUN: [&str; 11] = ["evolve", "exp1a", "--setting", "N,O", "--trials", "3", "--robots", "20", "--jobs", "1", "-q"];
/// A few seconds of evolution.
const LENGTH: [&str; 4] = ["--generations", "30", "--ticks", "300"];

fn kilobots(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots")).args(args).output().expect("the kilobots binary runs")
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// [`RUN`] into `out` with `extra` flags ([`LENGTH`] unless they say how long).
fn run(out: &Path, extra: &[&str]) -> Output {
    let mut args = RUN.to_vec();
    if !extra.contains(&"--generations") {
        args.extend(LENGTH);
    }
    args.extend(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    kilobots(&args)
}

/// Every file a run leaves, but the lock and config.yaml's comment naming its folder.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in ["", "populations", "figures", "bag"] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(dir.join(sub)).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        for p in names.into_iter().filter(|p| p.is_file()) {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let mut bytes = std::fs::read(&p).unwrap();
            if name == ".lock" {
                continue;
            }
            if name == "config.yaml" {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .filter(|l| !l.starts_with("#   kilobots evolve"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into();
            }
            files.push((format!("{sub}/{name}"), bytes));
        }
    }
    assert!(files.len() > 10, "only {} files in {}", files.len(), dir.display());
    files
}

fn rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv")).map_or(0, |t| t.lines().count().saturating_sub(1))
}

#[test]
fn slices_run_apart_then_merged_give_the_single_run_s_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    ok(run(&whole, &[]));
    let parts: Vec<PathBuf> = (0..3).map(|i| tmp.path().join(format!("part{i}"))).collect();
    for (i, part) in parts.iter().enumerate() {
        if i == 1 {
            continue;
        }
        let o = ok(run(part, &["--trial-slice", &format!("{i}/3")]));
        assert!(o.stderr.is_empty(), "quiet: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(rows(part), 2 * 30, "slice {i}/3 holds 2 of the 6 trials");
        assert!(!part.join("bag").exists(), "a slice writes no bag");
    }
    // Slice 1 is killed mid-run, then resumed.
    let mut args = RUN.to_vec();
    args.extend(LENGTH);
    args.extend(["--trial-slice", "1/3", "--out", parts[1].to_str().unwrap()]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_kilobots")).args(&args).stderr(Stdio::null()).spawn().unwrap();
    let began = Instant::now();
    while rows(&parts[1]) < 5 && began.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(rows(&parts[1]) < 2 * 30, "killed before its end");
    let p1 = parts[1].to_str().unwrap();
    let refused = kilobots(&["evolve", "--resume", p1, "--trial-slice", "0/3", "-q"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("holds slice 1/3"));
    ok(kilobots(&["evolve", "--resume", p1, "-q"]));
    assert_eq!(rows(&parts[1]), 2 * 30);

    let merged = tmp.path().join("merged");
    let mut args = vec!["merge", "-q", "--out", merged.to_str().unwrap()];
    args.extend(parts.iter().rev().map(|p| p.to_str().unwrap()));
    ok(kilobots(&args));
    let (a, b) = (outputs(&whole), outputs(&merged));
    assert_eq!(a.iter().map(|f| &f.0).collect::<Vec<_>>(), b.iter().map(|f| &f.0).collect::<Vec<_>>());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} of the merged slices differs from the single run's");
    }
}

#[test]
fn merge_refuses_parts_that_overlap_miss_a_trial_are_unfinished_or_of_another_config() {
    let tmp = tempfile::tempdir().unwrap();
    let quick = ["--generations", "2", "--ticks", "50"];
    let part = |name: &str, extra: &[&str]| {
        let dir = tmp.path().join(name);
        let mut args = quick.to_vec();
        args.extend(extra);
        ok(run(&dir, &args));
        dir.to_str().unwrap().to_string()
    };
    let (s0, s1) = (part("s0", &["--trial-slice", "0/2"]), part("s1", &["--trial-slice", "1/2"]));
    let other = part("other", &["--trial-slice", "1/2", "--seed", "9"]);
    let unfinished = tmp.path().join("unfinished");
    std::fs::create_dir_all(unfinished.join("checkpoints")).unwrap();
    for f in std::fs::read_dir(Path::new(&s1).join("checkpoints")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, unfinished.join("checkpoints").join(f.file_name().unwrap())).unwrap();
    }
    let log = unfinished.join("checkpoints/N_trial01.log");
    let first_line = std::fs::read_to_string(&log).unwrap().lines().next().unwrap().to_string() + "\n";
    std::fs::write(&log, first_line).unwrap();
    let unfinished = unfinished.to_str().unwrap().to_string();
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let empty = empty.to_str().unwrap().to_string();
    let out = tmp.path().join("out");
    let cases: [(Vec<&str>, &str); 5] = [
        (vec![&s0, &s0], "N_trial00 is in both"),
        (vec![&s0], "no part holds 3 of the run's trials: N_trial01, O_trial00, O_trial02"),
        (vec![&s0, &other], "is a run of another config"),
        (vec![&s0, &unfinished], "N_trial01 has 1 of 2 generations; finish it with `kilobots evolve --resume"),
        (vec![&s0, &empty], "is not a run folder (it holds no checkpoints/run.yaml)"),
    ];
    let cases = cases.into_iter().map(|(parts, says)| (out.to_str().unwrap(), parts, says));
    let into_a_part = (s1.as_str(), vec![s0.as_str(), s1.as_str()], "--out: must be a folder of its own");
    for (into, parts, says) in cases.chain([into_a_part]) {
        let mut args = vec!["merge", "--out", into];
        args.extend(parts);
        let o = kilobots(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, not {err}");
        assert!(err.contains(says), "{args:?}: `{}` should say {says}", err.trim_end());
        assert!(!out.exists(), "{args:?}: nothing written");
    }
    // The same two slices do merge.
    ok(kilobots(&["merge", "-q", "--record", "none", "--out", out.to_str().unwrap(), &s1, &s0]));
    assert_eq!(rows(&out), 6 * 2);
}

/// The sweeps' run: long enough that a slice is still running when the
/// Slurm test requeues it.
const SWEEP: [&str; 12] =
    ["exp1a", "--setting", "N,O", "--trials", "3", "--generations", "60", "--ticks", "3000", "--robots", "30", "-q"];

/// The single run the sweeps must equal, in `tmp/whole`.
fn single_run(tmp: &Path) -> Vec<(String, Vec<u8>)> {
    let whole = tmp.join("whole");
    let mut args = vec!["evolve"];
    args.extend(SWEEP);
    args.extend(["--out", whole.to_str().unwrap()]);
    ok(kilobots(&args));
    outputs(&whole)
}

fn assert_same(a: &[(String, Vec<u8>)], dir: &Path, how: &str) {
    let b = outputs(dir);
    assert_eq!(a.iter().map(|f| &f.0).collect::<Vec<_>>(), b.iter().map(|f| &f.0).collect::<Vec<_>>(), "{how}");
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{how}: {name} differs from the single run's");
    }
}

/// Whether every tool is on the PATH; skips naming `install` when not.
fn have_tools(tools: &[&str], install: &str) -> bool {
    let found = |t: &str| {
        Command::new("sh").args(["-c", &format!("command -v {t}")]).output().is_ok_and(|o| o.status.success())
    };
    let missing: Vec<&str> = tools.iter().copied().filter(|t| !found(t)).collect();
    if !missing.is_empty() {
        graph::skip(&format!("needs {} ({install})", missing.join(", ")));
    }
    missing.is_empty()
}

#[test]
fn a_sweep_under_gnu_parallel_merges_to_the_single_run_s_bytes() {
    if !have_tools(&["parallel"], "Debian: apt-get install parallel") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let reference = single_run(tmp.path());
    let run = tmp.path().join("run");
    let mut args = vec!["sweep"];
    args.extend(SWEEP.iter().filter(|a| **a != "-q"));
    args.extend(["--slices", "4", "--emit", "parallel", "--out", run.to_str().unwrap()]);
    let o = ok(kilobots(&args));
    assert!(String::from_utf8_lossy(&o.stdout).contains("4 slices of 6 trials"));
    let script = run.join("sweep/run.sh");
    let o = ok(Command::new("bash").arg(&script).output().unwrap());
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("slice 1/4: setting O trial 2 generation 60/60"),
        "a line per generation, naming its slice: {log}"
    );
    assert_same(&reference, &run, "4 slices under GNU parallel");
    // Run again, it continues each slice from its checkpoints and merges the same.
    ok(Command::new("bash").arg(&script).output().unwrap());
    assert_same(&reference, &run, "the sweep run twice");
}

#[test]
fn a_slurm_job_array_with_a_requeued_task_merges_to_the_single_run_s_bytes() {
    let slurm = ["slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "munged", "mungekey"];
    if !have_tools(&slurm, "Debian: apt-get install slurm-wlm munge") || !graph::have_root_namespaces() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let reference = single_run(tmp.path());
    let work = tmp.path().join("cluster");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm_sweep.sh");
    let flags: Vec<&str> = SWEEP.iter().copied().filter(|a| *a != "-q").collect();
    let command =
        format!("bash {} {} {} {}", script.display(), env!("CARGO_BIN_EXE_kilobots"), work.display(), flags.join(" "));
    let o = graph::in_namespace(&command).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "the Slurm sweep failed:\n{out}\n{err}");
    assert!(out.trim_end().ends_with("requeued slice 1"), "{out}");
    assert_same(&reference, &work.join("run"), "3 Slurm tasks, one requeued");
}
