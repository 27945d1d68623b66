//! `kilobots reproduce` and `kilobots plot` as a user runs them: a small
//! reproduction of one experiment writes the same outputs as `evolve` for
//! all six settings, the figures (PNG and SVG, each PNG under 300 KB) and a
//! report; `plot` redraws the same report from the files; and the arena
//! snapshots re-run the final generation exactly; a study committed with
//! its data regenerates from it.

use kilobot_report::output::read_run;
use kilobot_report::snapshot::final_generation_frames;
use std::process::Command;

fn kilobots(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots")).args(args).output().expect("the kilobots binary runs")
}

#[test]
fn reproduce_writes_every_setting_figures_and_report_and_plot_redraws_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("repro");
    let o = kilobots(&[
        "reproduce",
        "exp2a",
        "--trials",
        "2",
        "--generations",
        "12",
        "--ticks",
        "400",
        "--robots",
        "16",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exp = out.join("exp2a");
    let csv = std::fs::read_to_string(exp.join("generations.csv")).unwrap();
    for setting in ["O", "OM", "ODM", "N", "NM", "NDM"] {
        assert_eq!(csv.lines().filter(|l| l.starts_with(&format!("{setting},"))).count(), 2 * 12, "{setting}");
        for stem in
            [format!("snapshots_{setting}"), "group_performance".into(), "motor_speeds".into(), "behaviour".into()]
        {
            for ext in ["png", "svg"] {
                let f = exp.join("figures").join(format!("{stem}.{ext}"));
                let size = std::fs::metadata(&f).unwrap_or_else(|_| panic!("{} missing", f.display())).len();
                assert!(size > 1000, "{} is nearly empty", f.display());
                if ext == "png" {
                    assert!(size < 300_000, "{} is {size} bytes", f.display());
                }
            }
        }
    }
    let report = std::fs::read_to_string(exp.join("report.md")).unwrap();
    assert!(report.contains("| NDM |") && report.contains("convergence generation"), "{report}");

    // `plot` rebuilds the report from the files alone.
    std::fs::remove_file(exp.join("report.md")).unwrap();
    std::fs::remove_dir_all(exp.join("figures")).unwrap();
    let o = kilobots(&["plot", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(exp.join("report.md")).unwrap(), report);
    assert!(exp.join("figures/snapshots_N.png").exists());
}

#[test]
fn snapshots_replay_the_final_generation_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = kilobots(&[
        "evolve",
        "exp2a",
        "--setting",
        "NDM",
        "--trials",
        "1",
        "--generations",
        "4",
        "--ticks",
        "2500",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (cfg, results) = read_run(&out).unwrap();
    let frames = final_generation_frames(&cfg, &results[0]).unwrap();
    assert_eq!(frames.iter().map(|f| f.tick).collect::<Vec<_>>(), vec![0, 2000, 2500]);
    assert!(!frames[1].lights[0].on && frames[1].lights[1].on, "light 0 is off from tick 2000");
    // The last frame is where the final generation's evaluation ended: its
    // largest cluster matches the recorded metric.
    let last = frames.last().unwrap();
    let largest = (0..last.clusters.len()).map(|c| last.clusters.iter().filter(|&&x| x == c).count()).max().unwrap();
    let recorded = results[0].generations.last().unwrap().metrics.largest_cluster_fraction;
    assert_eq!(largest as f64 / last.poses.len() as f64, recorded);
}

#[test]
fn plot_and_reproduce_refuse_bad_input() {
    let o = kilobots(&["plot", "/nonexistent/results"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no results here"));
    let o = kilobots(&["reproduce", "exp3", "--out", "/tmp/never-written"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown experiment 'exp3'"));
    assert!(!std::path::Path::new("/tmp/never-written").exists());
}

/// Copies a committed run's config.yaml and populations/ (plain or
/// compressed) into a fresh folder, runs `kilobots plot` on it, and checks
/// that the report and every committed figure come out byte for byte;
/// returns how many files it compared.
fn regenerates_from_its_data(study: &std::path::Path) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("study");
    std::fs::create_dir_all(copy.join("populations")).unwrap();
    std::fs::copy(study.join("config.yaml"), copy.join("config.yaml")).unwrap();
    for p in std::fs::read_dir(study.join("populations")).unwrap() {
        let p = p.unwrap().path();
        std::fs::copy(&p, copy.join("populations").join(p.file_name().unwrap())).unwrap();
    }
    let o = kilobots(&["plot", copy.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut compared = 0;
    for f in std::iter::once("report.md".to_string()).chain(
        std::fs::read_dir(study.join("figures"))
            .unwrap()
            .map(|e| format!("figures/{}", e.unwrap().file_name().to_str().unwrap())),
    ) {
        let (want, got) = (std::fs::read(study.join(&f)).unwrap(), std::fs::read(copy.join(&f)).unwrap());
        assert!(want == got, "{}: {f} differs from the committed one", study.display());
        compared += 1;
    }
    compared
}

/// The held-out studies committed with their data
/// (docs/evolvability/evolved-EXP-seed11 and its blind control, the
/// optimisers of docs/evolvability/optimisers-exp1a-seed11, and
/// the runs of docs/reality-gap/: config.yaml,
/// populations/, which hold every generation's record, plain or zstd)
/// regenerate their reports and every figure byte for byte with `kilobots
/// plot`, without evolving again.
#[test]
fn a_committed_study_regenerates_its_report_and_figures_from_its_data() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for study in [
        "evolvability/evolved-exp1a-seed11",
        "evolvability/evolved-exp1a-seed11-blind",
        "evolvability/evolved-exp1b-seed11",
        "evolvability/evolved-exp1b-seed11-blind",
        "evolvability/evolved-exp2a-seed11",
        "evolvability/evolved-exp2a-seed11-blind",
        "evolvability/evolved-exp2b-seed11",
        "evolvability/evolved-exp2b-seed11-blind",
        "evolvability/optimisers-exp1a-seed11/ga",
        "evolvability/optimisers-exp1a-seed11/es",
        "evolvability/optimisers-exp1a-seed11/cmaes",
        "reality-gap/exp1a-kilobot-seed11",
        "reality-gap/exp1a-kilobot-seed1",
        "reality-gap/exp1a-kilobot-blind-seed1",
    ] {
        let compared = regenerates_from_its_data(&root.join("docs").join(study));
        assert!(compared >= 9, "{study}: the report and the figures, PNG and SVG ({compared} files)");
    }
}

/// A comparison of docs/evolvability regenerates from the runs' data its
/// study script keeps in docs/evolvability/runs/ (config.yaml,
/// generations.csv.zst, final populations): `kilobots compare` of exp1b's
/// K = 5 setup and its blind control, as run_study.sh calls it, gives the
/// committed compare.md and figure byte for byte (re-measuring the final
/// populations on their placements, no evolution).
#[test]
fn a_study_comparison_regenerates_from_the_kept_runs() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (runs, committed) = (root.join("docs/evolvability/runs/study"), root.join("docs/evolvability/exp1b-k5-blind"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("exp1b-k5-blind");
    let o = kilobots(&[
        "compare",
        "--out",
        out.to_str().unwrap(),
        &format!("K=5 (NDM)={}", runs.join("exp1b-k5").display()),
        &format!("K=5 blind (BDM)={}", runs.join("exp1b-k5-blind").display()),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["compare.md", "comparison.png", "comparison.svg"] {
        let (want, got) = (std::fs::read(committed.join(f)).unwrap(), std::fs::read(out.join(f)).unwrap());
        assert!(want == got, "{f} differs from docs/evolvability/exp1b-k5-blind/{f}");
    }
}

/// The reproduction's four experiments regenerate their reports and
/// figures from their committed populations (zstd), as the study above.
#[test]
fn the_committed_reproduction_regenerates_its_reports_and_figures() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for exp in ["exp1a", "exp1b", "exp2a", "exp2b"] {
        let compared = regenerates_from_its_data(&root.join("docs/reproduction").join(exp));
        assert!(compared >= 10, "{exp}: the report and the figures ({compared} files)");
    }
}

/// The sensitivity study's tables and figures (docs/sensitivity/EXPERIMENT.md,
/// .png, .svg) regenerate byte for byte from its committed data (each variant's config.yaml and
/// generations.csv.zst) with `kilobots sensitivity`, the model as specified
/// first and the other variants in byte order, as run_sensitivity.sh lists them.
#[test]
fn the_sensitivity_tables_regenerate_from_the_committed_data() {
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/sensitivity");
    let mut tables = 0;
    for exp in ["exp1a", "exp1b", "exp2a", "exp2b"] {
        let committed = docs.join(format!("{exp}.md"));
        if !committed.exists() {
            continue;
        }
        let mut variants: Vec<String> = std::fs::read_dir(&docs)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.starts_with(&format!("{exp}-")) && docs.join(n).is_dir())
            .collect();
        variants.sort();
        let specified = format!("{exp}-specified");
        variants.retain(|v| *v != specified);
        variants.insert(0, specified);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("{exp}.md"));
        let mut args = vec!["sensitivity".to_string(), "--out".into(), out.to_str().unwrap().into()];
        for v in &variants {
            args.push(format!("{}={}", &v[exp.len() + 1..], docs.join(v).display()));
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = kilobots(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for ext in ["md", "png", "svg"] {
            let name = format!("{exp}.{ext}");
            let (want, got) =
                (std::fs::read(docs.join(&name)).unwrap(), std::fs::read(dir.path().join(&name)).unwrap());
            assert!(want == got, "docs/sensitivity/{name} differs from what its data give");
        }
        tables += 1;
    }
    assert_eq!(tables, 4, "one table per experiment");
}
