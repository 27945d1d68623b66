//! The `kilobots` binary as a user runs it: a small evolve run leaves its
//! outputs, the same run with other `--jobs` writes the same bytes, and bad
//! input gets one clear line, exit code 2, and nothing written.

use std::path::Path;
use std::process::{Command, Output};

fn kilobots(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots")).args(args).output().expect("the kilobots binary runs")
}

fn small_run(out: &Path, jobs: &str) -> Output {
    small_run_with(out, jobs, "3")
}

/// [`small_run`] on one job with another master seed.
fn small_run_seeded(out: &Path, seed: &str) -> Output {
    small_run_with(out, "1", seed)
}

fn small_run_with(out: &Path, jobs: &str, seed: &str) -> Output {
    kilobots(&[
        "evolve",
        "exp1a",
        "--setting",
        "N,O",
        "--trials",
        "2",
        "--generations",
        "3",
        "--ticks",
        "200",
        "--robots",
        "12",
        "--seed",
        seed,
        "--jobs",
        jobs,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn evolve_writes_config_csv_populations_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = small_run(&out, "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("generations.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "setting,trial,generation,group_performance,best_fitness,mean_fitness,mean_left,mean_right,mean_light_distance_m,phototaxis_fraction,clusters,largest_cluster_fraction"
    );
    assert_eq!(lines.count(), 2 * 2 * 3);
    for f in ["N_trial00.json", "N_trial01.json", "O_trial00.json", "O_trial01.json"] {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("populations").join(f)).unwrap()).unwrap();
        let pop = json["final_population"].as_array().unwrap();
        assert_eq!(pop.len(), 12, "{f}: one individual per robot");
        assert_eq!(pop[0]["genes"].as_array().unwrap().len(), 20);
    }
    assert!(out.join("figures/group_performance.svg").exists());

    // The written config re-runs to the same results.
    let again = dir.path().join("again");
    let o = kilobots(&[
        "evolve",
        out.join("config.yaml").to_str().unwrap(),
        "--jobs",
        "1",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(csv, std::fs::read_to_string(again.join("generations.csv")).unwrap());
}

#[test]
fn jobs_do_not_change_the_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(small_run(&a, "1").status.success());
    assert!(small_run(&b, "2").status.success());
    for file in ["generations.csv", "bag/bag_0.mcap", "bag/metadata.yaml"] {
        let read = |p: &Path| std::fs::read(p.join(file)).unwrap();
        assert!(read(&a) == read(&b), "{file} differs between 1 and 2 jobs");
    }
}

#[test]
fn presets_lists_every_preset_and_setting() {
    let o = kilobots(&["presets"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for name in ["exp1a", "exp1b", "exp2a", "exp2b", "O, OM, ODM, N, NM, NDM"] {
        assert!(text.contains(name), "{name} missing from:\n{text}");
    }
}

/// Runs `args` (with an --out inside a fresh folder), expects exit code 2,
/// one error line naming `needle`, and no output folder.
fn refused(args: &[&str], needle: &str) {
    refused_with(args, needle, true)
}

/// As [`refused`], for argument errors that clap reports: its first line
/// names the argument, then it adds a usage hint.
fn refused_by_clap(args: &[&str], needle: &str) {
    refused_with(args, needle, false)
}

fn refused_with(args: &[&str], needle: &str, one_line: bool) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--out", out.to_str().unwrap()]);
    let o = kilobots(&all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.lines().next().unwrap_or("").contains(needle),
        "{args:?}: expected '{needle}' in the first line of: {err}"
    );
    if one_line {
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line expected, got: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{args:?}: something was written");
}

fn config_with(replace: &str, with: &str) -> tempfile::NamedTempFile {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/presets/exp1a.yaml")).unwrap();
    assert!(text.contains(replace), "preset has no '{replace}'");
    let f = tempfile::Builder::new().suffix(".yaml").tempfile().unwrap();
    std::fs::write(f.path(), text.replacen(replace, with, 1)).unwrap();
    f
}

#[test]
fn bad_input_is_one_clear_line_and_exit_code_2() {
    refused(&["evolve", "exp9"], "unknown preset 'exp9'");
    refused_by_clap(&["evolve", "exp1a", "--setting", "X"], "unknown setting 'X'");
    refused_by_clap(
        &["evolve", "exp1a", "--physics", "rapier"],
        "unknown physics backend 'rapier': kinematic or rapier2d",
    );
    refused_by_clap(&["evolve", "exp1a", "--transport", "dds"], "--transport");
    refused_by_clap(
        &["evolve", "exp1a", "--motion", "wheels"],
        "unknown motion model 'wheels': differential or kilobot",
    );
    refused(&["evolve", "exp1a", "--robots", "5000"], "sim.robots.count: must be between 1 and");
    refused(&["evolve", "exp1a", "--ticks", "0"], "sim.ticks: must be between 1 and 100000000, got 0");
    refused(&["evolve", "exp1a", "--generations", "0"], "generations: must be between 1 and 100000, got 0");
    refused(&["evolve", "exp1a", "--jobs", "0"], "--jobs");
    refused_by_clap(&["evolve", "exp1a", "--trials=-1"], "--trials");
    refused_by_clap(&["evolve", "exp1a", "--robots", "many"], "--robots");

    refused(
        &["evolve", "exp1a", "--light-noise-probability", "2"],
        "sim.noise.light_probability: must be a probability in [0, 1], got 2",
    );
    refused_by_clap(&["evolve", "exp1a", "--index-bins", "wide"], "'wide' is neither 'full' nor 'reachable'");
    refused_by_clap(&["evolve", "exp1a", "--distance-aggregate", "median"], "--distance-aggregate");
    refused(&["evolve", "exp1a", "--foxglove", "--foxglove-rate=-1"], "--foxglove-rate: -1 is not a rate >= 0");
    refused(&["evolve", "exp1a", "--foxglove", "--foxglove-rate", "NaN"], "--foxglove-rate: NaN is not a rate >= 0");
    refused(&["evolve", "exp1a", "--foxglove-wait"], "--foxglove: --foxglove-wait needs --foxglove [ADDR]");
    refused_by_clap(
        &["evolve", "exp1a", "--foxglove-show", "final"],
        "the following required arguments were not provided",
    );
    refused_by_clap(&["evolve", "exp1a", "--foxglove", "localhost"], "--foxglove");
    refused_by_clap(
        &["evolve", "exp1a", "--transport", "ros2", "--ros-distro", "hubmle"],
        "'hubmle' is not a ROS 2 distribution: one of foxy, galactic, humble",
    );
    refused_by_clap(&["evolve", "exp1a", "--trial-slice", "3/3"], "'3/3' is not I/N with 0 <= I < N");
    refused(&["evolve", "exp1a", "--trial-slice", "0/2", "--transport", "ros2"], "--trial-slice: runs embedded only");
    refused(
        &["sweep", "exp1a", "--slices", "61", "--emit", "slurm"],
        "--slices: 61 slices for 60 (setting, trial) pairs",
    );
    refused_by_clap(&["sweep", "exp1a", "--slices", "0", "--emit", "slurm"], "--slices");
    refused_by_clap(&["sweep", "exp1a", "--slices", "2", "--emit", "condor"], "--emit");
    let f = config_with("range_mm: 100.0", "range_mm: 30.0");
    refused(&["evolve", f.path().to_str().unwrap(), "--index-bins", "reachable"], "index_bins: reachable bins start");

    let f = config_with("crossover_rate: 0.3", "crossover_rate: 1.5");
    refused(&["evolve", f.path().to_str().unwrap()], "ga.crossover_rate");
    let f = config_with("light_probability: 0.2", "light_probability: 1.2");
    refused(&["evolve", f.path().to_str().unwrap()], "sim.noise.light_probability: must be a probability in [0, 1]");
    let f = config_with("distance_sigma_mm: 1.0", "distance_sigma_mm: -1.0");
    refused(&["evolve", f.path().to_str().unwrap()], "sim.noise.distance_sigma_mm");
    let f = config_with("kind: centre", "kind: disco");
    refused(&["evolve", f.path().to_str().unwrap()], "unknown variant `disco`");
    let f = config_with("seed: 1 ", "seed: [1 ");
    refused(&["evolve", f.path().to_str().unwrap()], "malformed config");
    let f = config_with("trials: 10 ", "trails: 10 ");
    refused(&["evolve", f.path().to_str().unwrap()], "unknown field `trails`");
}

#[test]
fn evaluate_runs_a_lut_file_and_a_population_and_renders_a_gif() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("run.gif");
    let lut = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/luts/hand_made_phototaxis.yaml");
    let o = kilobots(&[
        "evaluate",
        "exp1a",
        "--setting",
        "ND",
        "--lut",
        lut,
        "--ticks",
        "300",
        "--evaluations",
        "2",
        "--render",
        gif.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.lines().count(), 1 + 2 + 1, "header, two evaluations, the mean: {text}");
    // The share over the evaluation and over its last half, per evaluation and in the mean.
    assert!(text.lines().next().unwrap().ends_with("phototaxis_over_time  over_last_half"), "{text}");
    let mean = text.lines().last().unwrap();
    assert!(mean.contains("(over time: ") && mean.contains(", over the last half: "), "{text}");
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");

    // A population file from evolve, as a swarm and as its best individual.
    let run = dir.path().join("run");
    assert!(small_run(&run, "2").status.success());
    let pop = run.join("populations/N_trial00.json");
    for extra in [&[][..], &["--best"][..]] {
        let mut args = vec!["evaluate", "exp1a", "--lut", pop.to_str().unwrap(), "--ticks", "200"];
        args.extend_from_slice(extra);
        let o = kilobots(&args);
        assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let o = kilobots(&["evaluate", "exp1a", "--lut", pop.to_str().unwrap(), "--robots", "30"]);
    assert_eq!(o.status.code(), Some(2), "a population of 12 on 30 robots is refused");
    let o = kilobots(&["evaluate", "exp1a", "--lut", "/nonexistent.yaml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read /nonexistent.yaml"));
}

#[test]
fn compare_draws_runs_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, out) = (dir.path().join("a"), dir.path().join("b"), dir.path().join("cmp"));
    assert!(small_run(&a, "1").status.success());
    assert!(small_run(&b, "1").status.success());
    let compare = |runs: [(&str, &Path); 2]| {
        let specs: Vec<String> = runs.iter().map(|(label, dir)| format!("{label}={}", dir.display())).collect();
        let o = kilobots(&["compare", "--out", out.to_str().unwrap(), &specs[0], &specs[1]]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("compare.md")).unwrap()
    };
    let md = compare([("first", &a), ("second", &b)]);
    assert!(md.contains("| first | 4 |") && md.contains("| second | 4 |"), "{md}");
    assert!(out.join("comparison.png").exists());
    // The same seeds on both sides: trials paired by (setting, seed), each
    // measure tested with the Wilcoxon signed-rank test; the runs are the
    // same, so every difference is zero and nothing is significant.
    assert!(md.contains("## Statistics") && md.contains("95% bootstrap intervals"), "{md}");
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| first vs second |")).collect();
    assert_eq!(rows.len(), 5, "one row per measure: {md}");
    assert!(rows.iter().all(|r| r.contains("| Wilcoxon signed-rank") && r.contains("| 0 pairs |")), "{md}");
    assert!(rows.iter().all(|r| r.contains("| 1.0000 | 1.0000 |")), "{md}");
    // Other seeds: not paired, so the Mann-Whitney U test.
    let c = dir.path().join("c");
    assert!(small_run_seeded(&c, "4").status.success());
    let md = compare([("first", &a), ("other", &c)]);
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| first vs other |")).collect();
    assert_eq!(rows.len(), 5, "{md}");
    assert!(rows.iter().all(|r| r.contains("| Mann-Whitney U") && r.contains("| 4 + 4 |")), "{md}");
    let o = kilobots(&["compare", "--out", out.to_str().unwrap(), "no-equals-sign"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A small exp1a run of a light setting and its blind control, with extra flags.
fn run_against_blind(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "evolve",
        "exp1a",
        "--setting",
        "N,B",
        "--trials",
        "3",
        "--generations",
        "3",
        "--ticks",
        "200",
        "--robots",
        "12",
        "--record",
        "none",
        "-q",
        "--out",
    ];
    args.push(out.to_str().unwrap());
    args.extend(extra);
    let o = kilobots(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn sensitivity_tests_settings_against_their_blind_control_and_variants_against_the_first_run() {
    let dir = tempfile::tempdir().unwrap();
    let (base, variant, md) = (dir.path().join("specified"), dir.path().join("alpha"), dir.path().join("s.md"));
    run_against_blind(&base, &[]);
    run_against_blind(&variant, &["--alpha", "1", "--index-bins", "reachable"]);
    let config = std::fs::read_to_string(variant.join("config.yaml")).unwrap();
    assert!(config.contains("index_bins: reachable") && config.contains("alpha: 1.0"), "{config}");
    // A study commits its generations compressed: the tables read either.
    let csv = variant.join("generations.csv");
    let packed = zstd::encode_all(std::fs::File::open(&csv).unwrap(), 3).unwrap();
    std::fs::write(variant.join("generations.csv.zst"), packed).unwrap();
    std::fs::remove_file(&csv).unwrap();
    let specs = [format!("specified={}", base.display()), format!("alpha-1={}", variant.display())];
    let o = kilobots(&["sensitivity", "--out", md.to_str().unwrap(), &specs[0], &specs[1]]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(
        text.contains("| alpha-1 | 3 | fitness.alpha: 3.0 -> 1.0; index_bins: (unset) -> \"reachable\" |"),
        "{text}"
    );
    // N against B in both runs, paired by trial seed; the variant's N and B
    // against the first run's, and the spin of each (left against right).
    let blind: Vec<&str> = text.lines().filter(|l| l.contains("| N | ") && l.contains("| B | ")).collect();
    assert_eq!(blind.len(), 2, "{text}");
    assert!(blind.iter().all(|l| l.contains("Wilcoxon signed-rank")), "{text}");
    assert_eq!(
        text.lines().filter(|l| l.starts_with("| alpha-1 | N |") || l.starts_with("| alpha-1 | B |")).count(),
        5
    );
    assert!(text.contains("## Motor speeds and spin") && text.contains("| specified | B |"), "{text}");
    // The run as specified against itself: every difference zero, nothing significant.
    let same = dir.path().join("same.md");
    let o = kilobots(&[
        "sensitivity",
        "--out",
        same.to_str().unwrap(),
        &specs[0],
        &specs[0].replace("specified=", "again="),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&same).unwrap();
    let rows: Vec<&str> =
        text.lines().filter(|l| l.starts_with("| again | N |") || l.starts_with("| again | B |")).collect();
    assert_eq!(rows.len(), 5, "{text}");
    assert!(
        rows.iter()
            .filter(|l| l.contains("| +0.000 | Wilcoxon signed-rank (0 pairs, exact) | 1.0000 | 1.0000 |"))
            .count()
            == 2,
        "{text}"
    );
    // Bad input: one line, exit code 2, nothing written.
    for (spec, needle) in [
        ("no-equals-sign".to_string(), "a run is LABEL=RUN_DIR"),
        (format!("x={}", dir.path().display()), "config.yaml"),
    ] {
        let o = kilobots(&["sensitivity", "--out", dir.path().join("bad.md").to_str().unwrap(), &spec]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle) && err.trim_end().lines().count() == 1, "{err}");
    }
    std::fs::remove_file(variant.join("generations.csv.zst")).unwrap();
    let o = kilobots(&["sensitivity", "--out", dir.path().join("bad.md").to_str().unwrap(), &specs[1]]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("neither generations.csv nor generations.csv.zst"), "{err}");
    assert!(!dir.path().join("bad.md").exists());
}
