//! No run is lost: `kilobots evolve` killed (SIGKILL, SIGTERM) at many
//! moments, then `--resume`d, writes byte for byte what an uninterrupted
//! run writes (generations.csv, populations, figures, bag); a second run
//! on a busy folder refuses at once; an unwritable folder or a folder of
//! another config fails before any work; bounds refuse one past the limit;
//! `inspect` catches a damaged chunk and `--recover` refuses garbage.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Two settings, two trials each: about a second and a half of evolution,
/// then the figures and the bag.
const RUN: [&str; 14] = [
    "evolve",
    "exp1a",
    "--setting",
    "N,NDM",
    "--trials",
    "2",
    "--generations",
    "150",
    "--ticks",
    "2000",
    "--robots",
    "30",
    "--record",
    "final",
];

/// Rows of a whole run: settings x trials x generations.
const ROWS: usize = 2 * 2 * 150;

fn kilobots() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kilobots"))
}

fn start(out: &Path) -> Child {
    start_with(out, &[])
}

/// [`RUN`] with `extra` flags, writing to `out`.
fn start_with(out: &Path, extra: &[&str]) -> Child {
    kilobots()
        .args(RUN)
        .args(extra)
        .args(["-q", "--out", out.to_str().unwrap()])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn resume(out: &Path) -> Command {
    let mut c = kilobots();
    c.args(["evolve", "--resume", out.to_str().unwrap(), "-q", "--record", "final"]);
    c
}

/// Resumes `out` to the end and checks that it continued from its
/// checkpoints (`done` generations) instead of starting over.
fn resume_to_the_end(out: &Path) {
    let done = journal_lines(out);
    let o =
        finished(kilobots().args(["evolve", "--resume", out.to_str().unwrap(), "--record", "final"]).output().unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    if done > 0 {
        assert!(
            err.contains(&format!("resuming: {done} generations already done")),
            "did not resume from {done}: {err}"
        );
    }
}

fn finished(o: Output) -> Output {
    assert!(o.status.success(), "failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Every file a run leaves that must not depend on how it was interrupted.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in ["", "populations", "figures", "bag"] {
        let mut names: Vec<_> = std::fs::read_dir(dir.join(sub)).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        for p in names.into_iter().filter(|p| p.is_file()) {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            // config.yaml names its folder; report.md its folder's config hash only; .lock the pid.
            if ["config.yaml", ".lock"].contains(&name.as_str()) {
                continue;
            }
            files.push((format!("{sub}/{name}"), std::fs::read(&p).unwrap()));
        }
    }
    assert!(files.len() > 10, "only {} files in {}", files.len(), dir.display());
    files
}

fn assert_same(reference: &[(String, Vec<u8>)], dir: &Path, how: &str) {
    let got = outputs(dir);
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(reference), names(&got), "{how}: other files");
    for ((name, a), (_, b)) in reference.iter().zip(&got) {
        assert!(a == b, "{how}: {name} differs from the uninterrupted run");
    }
}

/// An uninterrupted run in `tmp/reference`: what it wrote, and how long it took.
fn uninterrupted(tmp: &Path) -> (Vec<(String, Vec<u8>)>, Duration) {
    uninterrupted_with(tmp, &[])
}

/// [`uninterrupted`] with `extra` flags.
fn uninterrupted_with(tmp: &Path, extra: &[&str]) -> (Vec<(String, Vec<u8>)>, Duration) {
    let dir = tmp.join("reference");
    let began = Instant::now();
    finished(start_with(&dir, extra).wait_with_output().unwrap());
    (outputs(&dir), began.elapsed())
}

/// Moments of a run (as shares of its duration, inside its evolution), spread and repeatable.
fn moments(n: usize) -> Vec<f64> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..n)
        .map(|_| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            0.05 + 0.55 * ((x >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

fn kill_at(mut child: Child, after: Duration, signal: &str) -> std::process::ExitStatus {
    std::thread::sleep(after);
    let _ = Command::new("kill").args([signal, &child.id().to_string()]).status();
    child.wait().unwrap()
}

/// Complete lines (finished generations) in a run's checkpoint journals.
fn journal_lines(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir.join("checkpoints")) else { return 0 };
    entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "log"))
        .map(|p| std::fs::read_to_string(p).unwrap().matches('\n').count())
        .sum()
}

#[test]
fn sigkill_at_any_moment_then_resume_writes_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let (reference, took) = uninterrupted(tmp.path());
    let mut partial_seen = false;
    for (k, at) in moments(5).into_iter().enumerate() {
        let dir = tmp.path().join(format!("killed{k}"));
        let status = kill_at(start(&dir), took.mul_f64(at), "-KILL");
        assert!(!status.success(), "moment {at:.2}: the run ended before the kill; make it longer");
        let done = journal_lines(&dir);
        partial_seen |= done > 0 && done < ROWS;
        if k == 0 {
            // Killed again while resuming.
            kill_at(resume(&dir).stderr(Stdio::null()).spawn().unwrap(), took.mul_f64(0.3), "-KILL");
        }
        if k == 1 && done > 0 {
            // A kill in the middle of writing a checkpoint line leaves half a line.
            let log = std::fs::read_dir(dir.join("checkpoints"))
                .unwrap()
                .map(|e| e.unwrap().path())
                .find(|p| p.extension().is_some_and(|e| e == "log"))
                .unwrap();
            let mut f = std::fs::OpenOptions::new().append(true).open(log).unwrap();
            std::io::Write::write_all(&mut f, b"N,0,99,123.4,0.5").unwrap();
        }
        resume_to_the_end(&dir);
        assert_same(&reference, &dir, &format!("SIGKILL at {:.0}% of the run", at * 100.0));
    }
    assert!(partial_seen, "no kill landed in the middle of the evolution");
}

#[test]
fn a_killed_cma_es_or_es_run_resumes_to_the_same_bytes() {
    // The strategies' state (mean, step size, evolution paths, covariance) is
    // in no checkpoint: --resume rebuilds it by asking and telling again over
    // the journal's fitness, so it must come back bit for bit, and the
    // optimiser must come back from the run's config.yaml.
    for optimizer in ["cmaes", "es"] {
        let tmp = tempfile::tempdir().unwrap();
        let extra = ["--optimizer", optimizer];
        let (reference, took) = uninterrupted_with(tmp.path(), &extra);
        let dir = tmp.path().join("killed");
        let status = kill_at(start_with(&dir, &extra), took.mul_f64(0.45), "-KILL");
        assert!(!status.success(), "{optimizer}: the run ended before SIGKILL");
        assert!(journal_lines(&dir) > 0, "{optimizer}: killed before its first checkpoint");
        resume_to_the_end(&dir);
        assert_same(&reference, &dir, &format!("SIGKILL of a {optimizer} run"));
    }
}

#[test]
fn sigterm_writes_what_ran_exits_143_and_resumes_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let (reference, took) = uninterrupted(tmp.path());
    for (k, (at, signal, code)) in
        [(0.2, "-TERM", 143), (0.45, "-TERM", 143), (0.3, "-HUP", 129)].into_iter().enumerate()
    {
        let dir = tmp.path().join(format!("term{k}"));
        let status = kill_at(start(&dir), took.mul_f64(at), signal);
        assert_eq!(status.code(), Some(code), "{signal} at {at}");
        let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
        let rows = csv.lines().count() - 1;
        assert!(rows > 0 && rows < ROWS, "{rows} rows written after SIGTERM at {at}");
        assert!(dir.join("figures/group_performance.png").exists(), "figures of what ran");
        resume_to_the_end(&dir);
        assert_same(&reference, &dir, &format!("SIGTERM at {at}"));
    }
}

#[test]
fn a_second_signal_quits_at_once_and_the_checkpoints_still_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (reference, took) = uninterrupted(tmp.path());
    let dir = tmp.path().join("twice");
    let child = start(&dir);
    std::thread::sleep(took.mul_f64(0.3));
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    std::thread::sleep(Duration::from_millis(20));
    let quit = Instant::now();
    let status = kill_at(child, Duration::ZERO, "-TERM");
    assert_eq!(status.code(), Some(143));
    assert!(quit.elapsed() < Duration::from_millis(500), "the second signal did not quit at once");
    resume_to_the_end(&dir);
    assert_same(&reference, &dir, "two SIGTERMs");
}

#[test]
fn a_stopped_reproduction_resumes_experiment_by_experiment() {
    let tmp = tempfile::tempdir().unwrap();
    let args =
        ["reproduce", "exp1a", "--trials", "1", "--generations", "60", "--ticks", "3000", "--robots", "20", "-q"];
    let go = |out: &Path| kilobots().args(args).arg("--out").arg(out).stderr(Stdio::null()).spawn().unwrap();
    let began = Instant::now();
    let reference = tmp.path().join("reference");
    finished(go(&reference).wait_with_output().unwrap());
    let took = began.elapsed();
    let dir = tmp.path().join("stopped");
    kill_at(go(&dir), took.mul_f64(0.3), "-KILL");
    let done = journal_lines(&dir.join("exp1a"));
    assert!(done > 0 && done < 6 * 60, "{done} generations checkpointed before the kill");
    let o = finished(kilobots().args(&args[..args.len() - 1]).arg("--out").arg(&dir).arg("--resume").output().unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("resuming: {done} generations already done")), "{err}");
    let read = |d: &Path| std::fs::read(d.join("exp1a/generations.csv")).unwrap();
    assert_eq!(read(&reference), read(&dir));
}

#[test]
fn a_second_run_on_a_busy_folder_refuses_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("busy");
    let first = start(&dir);
    let deadline = Instant::now() + Duration::from_secs(20);
    while !dir.join(".lock").exists() {
        assert!(Instant::now() < deadline, "the first run never took its folder");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));
    let began = Instant::now();
    let second = kilobots().args(RUN).args(["-q", "--seed", "2", "--out", dir.to_str().unwrap()]).output().unwrap();
    assert!(began.elapsed() < Duration::from_secs(5), "the second run did not refuse at once");
    assert_eq!(second.status.code(), Some(2));
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(err.contains(&format!("another run (pid {})", first.id())), "{err}");
    finished(first.wait_with_output().unwrap());
    let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + ROWS, "the first run's rows are all there");
}

#[test]
fn an_unwritable_or_foreign_folder_fails_before_any_work() {
    let began = Instant::now();
    let o = kilobots().args(RUN).args(["-q", "--out", "/proc/kilobots_cannot_write_here"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not writable"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(began.elapsed() < Duration::from_secs(2), "it ran before failing");

    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let small = ["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "2", "--ticks", "100", "-q"];
    let run =
        |extra: &[&str]| kilobots().args(small).args(extra).args(["--out", dir.to_str().unwrap()]).output().unwrap();
    finished(run(&[]));
    finished(run(&[])); // the same config again: a re-run
    let other = run(&["--seed", "5"]);
    assert_eq!(other.status.code(), Some(2));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("holds a run of another config") && err.contains("--force"), "{err}");
    finished(run(&["--seed", "5", "--force"]));
    let nothing = kilobots().args(["evolve", "--resume", tmp.path().to_str().unwrap()]).output().unwrap();
    assert_eq!(nothing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&nothing.stderr).contains("nothing to resume"));
}

#[test]
fn every_bound_refuses_one_past_it_naming_the_field() {
    for (flag, past, field) in [
        ("--generations", "100001", "generations: must be between 1 and 100000"),
        ("--trials", "10001", "trials: must be between 1 and 10000"),
        ("--ticks", "100000001", "sim.ticks: must be between 1 and 100000000"),
        ("--robots", "10001", "sim.robots.count: must be at most 10000"),
        ("--generations", "60000", "generations: settings x trials x generations x robots is too large"),
    ] {
        let o =
            kilobots().args(["evolve", "exp1a", flag, past, "--out", "/tmp/kilobots_never_written"]).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{flag} {past}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(field), "{flag} {past}: {err}");
        assert!(!Path::new("/tmp/kilobots_never_written").exists());
    }
}

#[test]
fn inspect_catches_a_damaged_chunk_and_recover_refuses_garbage() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let small = ["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "3", "--ticks", "300"];
    finished(
        kilobots().args(small).args(["--robots", "10", "-q", "--record", "all", "--out"]).arg(&dir).output().unwrap(),
    );
    let bag = dir.join("bag/bag_0.mcap");
    finished(kilobots().arg("inspect").arg(&bag).output().unwrap());
    let bytes = std::fs::read(&bag).unwrap();
    for at in [0.2, 0.5, 0.8] {
        let mut damaged = bytes.clone();
        let from = (bytes.len() as f64 * at) as usize;
        damaged[from..from + 100].iter_mut().for_each(|b| *b ^= 0x5a);
        let path = tmp.path().join(format!("damaged{at}.mcap"));
        std::fs::write(&path, damaged).unwrap();
        let o = kilobots().arg("inspect").arg(&path).output().unwrap();
        assert!(!o.status.success(), "100 bytes flipped at {at} of the file passed inspect");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("chunk") || err.contains("MCAP"), "{err}");
    }
    let garbage = tmp.path().join("garbage.mcap");
    std::fs::write(&garbage, (0..5000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect::<Vec<u8>>())
        .unwrap();
    let o = kilobots().args(["inspect", "--recover"]).arg(&garbage).output().unwrap();
    assert!(!o.status.success(), "garbage recovered: {}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn a_stop_signal_is_honoured_within_a_second_inside_a_long_evaluation() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("long");
    // One evaluation of 3 x 10^7 robot-ticks: two seconds or more here.
    let child = kilobots()
        .args(["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "2", "--ticks", "600000"])
        .args(["-q", "--jobs", "1", "--record", "none", "--out", dir.to_str().unwrap()])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    let signalled = Instant::now();
    let status = kill_at(child, Duration::ZERO, "-INT");
    assert_eq!(status.code(), Some(130));
    assert!(signalled.elapsed() < Duration::from_secs(1), "took {:?} to stop", signalled.elapsed());
    assert_eq!(journal_lines(&dir), 0, "the abandoned generation is not checkpointed");
}
