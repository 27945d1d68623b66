//! `kilobots export kilolib` as a Kilobot owner uses it: the exported C
//! program, run on the host against a header of kilolib's API
//! (tests/kilolib/), picks the situation row our controller picks for every
//! reading under every setting, hears and drives as MODEL.md §5 and §10
//! say; it compiles for the ATmega328P with Debian's avr-gcc within the
//! chip's flash and RAM; and bad input is refused in one line with exit 2.

mod graph;

use kilobot_controller::{Alone, DistanceAggregate, LightTerm, Lut, NegativeLight, Sensors, SituationIndex, Task};
use kilobot_evolve::{ExperimentConfig, Overrides};
use kilobot_kilolib::{KilomboLight, KilomboWorld, LightModel, Program, motor_byte};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn kilobots(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kilobots")).args(args).output().expect("the kilobots binary runs")
}

fn here() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/kilolib")
}

/// Whether `tool --version` runs; skips (or, in CI, fails) naming it when not.
fn have(tool: &str, install: &str) -> bool {
    let ok = Command::new(tool).arg("--version").output().is_ok_and(|o| o.status.success());
    if !ok {
        graph::skip(&format!("needs {tool} ({install})"));
    }
    ok
}

/// Compiles tests/kilolib/host.c around the main.c in `dir` with the host's
/// C compiler; returns the binary.
fn host_program(dir: &Path, defines: &[&str]) -> PathBuf {
    let bin = dir.join(format!("host{}", defines.len()));
    let o = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1"])
        .args(defines)
        .arg("-I")
        .arg(here())
        .arg("-I")
        .arg(dir)
        .arg(here().join("host.c"))
        .arg("-o")
        .arg(&bin)
        .output()
        .expect("cc runs");
    assert!(
        o.status.success(),
        "the exported program does not compile on the host:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    bin
}

/// Feeds `input` to the host program; its answer lines.
fn run_host(bin: &Path, input: &str) -> Vec<String> {
    let mut child =
        Command::new(bin).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().expect("the host program runs");
    let mut stdin = child.stdin.take().unwrap();
    let text = input.to_string();
    let feeder = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert!(out.status.success(), "the host program failed on its input ({:?})", out.status);
    String::from_utf8(out.stdout).unwrap().lines().map(str::to_string).collect()
}

/// A small deterministic generator, so that the grids are the same every run.
struct Draw(u64);
impl Draw {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

fn one_lut_program(index: SituationIndex, lut: Lut) -> Program {
    Program {
        source: "tests/kilolib.rs".into(),
        setting: "test".into(),
        index,
        max_messages: 4,
        luts: vec![lut],
        light: LightModel { height_m: 0.1, intensity: 1.0, far_m: 0.5 },
        tick_s: 0.1,
        world: KilomboWorld {
            arena_m: 1.0,
            radius_m: 0.0165,
            lights: vec![KilomboLight { from: [0.0, 0.0], to: [0.0, 0.0], off_tick: None }],
            ticks: 5000,
            noise_probability: 0.2,
            noise_amplitude: 1.0,
        },
    }
}

fn every_index() -> Vec<SituationIndex> {
    let mut all = Vec::new();
    for task in [Task::Positive, Task::Negative] {
        for light in [LightTerm::Original, LightTerm::Normalised, LightTerm::Blind] {
            for distance in [DistanceAggregate::Sum, DistanceAggregate::Mean] {
                for alone in [Alone::Worst, Alone::Range] {
                    for lowest_value in [0.0, 33.0] {
                        let negative = if task == Task::Negative {
                            vec![NegativeLight::Inverse, NegativeLight::Linear]
                        } else {
                            vec![NegativeLight::Inverse]
                        };
                        for negative_light in negative {
                            all.push(SituationIndex {
                                task,
                                light,
                                distance,
                                range_mm: 100.0,
                                alone,
                                negative_light,
                                lowest_value,
                            });
                        }
                    }
                }
            }
        }
    }
    all
}

#[test]
fn the_exported_program_picks_our_row_for_every_reading_under_every_setting() {
    if !have("cc", "a C compiler") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let lut = Lut::from_genes(&[0.5; 20]).unwrap();
    // Every light reading near the light and the extremes, a stride elsewhere;
    // distance sets of 0 to 4 messages, whole mm in the range.
    let lights: Vec<u16> = (0..=1024).filter(|r| r % 5 == 0 || *r >= 1000 || *r <= 12).collect();
    let mut draw = Draw(0x9e37_79b9_7f4a_7c15);
    let mut sets: Vec<Vec<u8>> = vec![vec![]];
    sets.extend((0..=100).step_by(7).map(|d| vec![d as u8]));
    for _ in 0..40 {
        let n = 1 + draw.below(4) as usize;
        sets.push((0..n).map(|_| draw.below(101) as u8).collect());
    }
    sets.push(vec![100; 4]);
    sets.push(vec![0; 4]);
    let mut rows_seen = [false; 11];
    let indexes = every_index();
    for (i, index) in indexes.iter().enumerate() {
        let case = dir.path().join(format!("case{i}"));
        one_lut_program(*index, lut.clone()).write(&case).unwrap();
        let bin = host_program(&case, &[]);
        let mut input = String::new();
        let mut expected = Vec::new();
        for &r in &lights {
            for set in &sets {
                input.push_str(&format!("row {r} {}", set.len()));
                for d in set {
                    input.push_str(&format!(" {d}"));
                }
                input.push('\n');
                let distances: Vec<f64> = set.iter().map(|&d| d as f64).collect();
                expected.push(index.row(&Sensors::new(r as f64 / 1024.0, &distances)));
            }
        }
        let got = run_host(&bin, &input);
        assert_eq!(got.len(), expected.len());
        let mut distinct = std::collections::BTreeSet::new();
        for ((g, e), line) in got.iter().zip(&expected).zip(input.lines()) {
            assert_eq!(g, &e.to_string(), "{index:?}: `{line}` gives row {g} in C, {e} in kilobots");
            rows_seen[*e] = true;
            distinct.insert(*e);
        }
        assert!(distinct.len() >= 2, "{index:?}: the grid reaches only rows {distinct:?}");
    }
    assert!(rows_seen[1..].iter().all(|&s| s), "every row 1..10 is reached under some setting: {rows_seen:?}");
}

/// The window of MODEL.md §4 as a robot keeps it: the senders within
/// range, each once (its latest distance), the nearest `max` of them.
fn heard(messages: &[(u8, u16)], range: u8, max: usize) -> Vec<f64> {
    let mut latest: Vec<(u8, u16)> = Vec::new();
    for &(mm, uid) in messages {
        latest.retain(|m| m.1 != uid);
        latest.push((mm, uid));
    }
    let mut kept: Vec<u8> = latest.iter().map(|m| m.0).filter(|&mm| mm <= range).collect();
    kept.sort_unstable();
    kept.truncate(max);
    kept.into_iter().map(f64::from).collect()
}

/// The motor powers of a motor byte under the host stub's calibration
/// (tests/kilolib/host.c: turn 71 and 72, straight 73 and 74).
fn powers(byte: u8) -> String {
    match byte {
        3 => "73 74",
        1 => "71 0",
        2 => "0 72",
        _ => "0 0",
    }
    .to_string()
}

#[test]
fn each_robot_steps_with_the_nearest_senders_it_heard_and_drives_its_lut_as_a_kilobot() {
    if !have("cc", "a C compiler") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // A population of three LUTs with every motor byte in every one.
    let mut draw = Draw(7);
    let genomes: Vec<Vec<f64>> = (0..3).map(|_| (0..20).map(|_| draw.below(11) as f64 / 10.0).collect()).collect();
    let individuals: Vec<String> =
        genomes.iter().enumerate().map(|(i, g)| format!(r#"{{"genes": {g:?}, "fitness": {i}}}"#)).collect();
    let pop = dir.path().join("pop.json");
    std::fs::write(&pop, format!(r#"{{"final_population": [{}]}}"#, individuals.join(", "))).unwrap();
    let out = dir.path().join("robot");
    let o = kilobots(&[
        "export",
        "kilolib",
        "exp1a",
        "--setting",
        "ND",
        "--lut",
        pop.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("3 LUTs, one per kilo_uid"));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("differential drive"),
        "exp1a evolves under the paper's drive: said"
    );

    let cfg = ExperimentConfig::resolve("exp1a", &Overrides::default()).unwrap();
    let index = cfg.index(&"ND".parse().unwrap());
    let bin = host_program(&out, &[]);
    let mut input = String::new();
    let mut expected = Vec::new();
    for uid in [0u16, 1, 2, 4, 300] {
        input.push_str(&format!("robot {uid}\n"));
        expected.push("ok".to_string());
        let lut = Lut::from_genes(&genomes[uid as usize % 3]).unwrap();
        let mut light = 0u16;
        for step in 0..400 {
            // Up to 7 messages from 5 senders (so some twice), some beyond the range.
            let messages: Vec<(u8, u16)> =
                (0..draw.below(8)).map(|_| (20 + draw.below(100) as u8, 10 + draw.below(5) as u16)).collect();
            // Now and then the ADC is busy (-1): the last reading stands.
            let adc: i32 = if step % 9 == 4 { -1 } else { draw.below(1024) as i32 };
            if adc >= 0 {
                light = adc as u16;
            }
            input.push_str(&format!("step {adc} {}", messages.len()));
            for (mm, sender) in &messages {
                input.push_str(&format!(" {mm} {sender}"));
            }
            input.push('\n');
            let sensors = Sensors::new(light as f64 / 1024.0, &heard(&messages, 100, 4));
            expected.push(powers(motor_byte(lut.row(index.row(&sensors)))));
        }
    }
    let got = run_host(&bin, &input);
    assert_eq!(got, expected);

    // The calibration: two measured spots map linearly onto the model's readings there.
    let main = std::fs::read_to_string(out.join("main.c")).unwrap();
    let model = |name: &str| -> i32 {
        let line = main.lines().find(|l| l.starts_with(&format!("#define {name} "))).unwrap();
        line.split_whitespace().nth(2).unwrap().parse().unwrap()
    };
    let (near, far) = (model("LIGHT_MODEL_NEAR"), model("LIGHT_MODEL_FAR"));
    assert_eq!((near, far), (838, 369), "1024 exp(-0.2) and 1024 exp(-2 sqrt(0.26))");
    let calibrated = host_program(&out, &["-DLIGHT_ADC_NEAR=700", "-DLIGHT_ADC_FAR=200"]);
    let adcs = [0, 199, 200, 201, 450, 700, 701, 1023];
    let input: String = adcs.iter().map(|a| format!("light {a}\n")).collect();
    let want: Vec<String> =
        adcs.iter().map(|a| (far + (a - 200) * (near - far) / (700 - 200)).clamp(0, 1024).to_string()).collect();
    assert_eq!(run_host(&calibrated, &input), want);
    assert_eq!(
        run_host(&bin, "light 0\nlight 512\nlight 1023\n"),
        ["0", "512", "1023"],
        "uncalibrated: the ADC as read"
    );
}

/// `avr-size`'s Berkeley line: (text + data, data + bss) in bytes.
fn avr_size(elf: &Path) -> (u64, u64) {
    let o = Command::new("avr-size").arg(elf).output().expect("avr-size runs");
    let text = String::from_utf8_lossy(&o.stdout);
    let f: Vec<u64> = text.lines().nth(1).unwrap().split_whitespace().take(3).map(|v| v.parse().unwrap()).collect();
    (f[0] + f[1], f[1] + f[2])
}

/// What the real kilolib takes, from its own blank program (kilolib at
/// commit b95fdafe of github.com/acornejo/kilolib, `make blank` with
/// Debian's gcc-avr 5.4.0: 7054 bytes of flash, 110 of RAM, avr-libc's
/// start-up included).
const KILOLIB_BLANK_FLASH: u64 = 7054;
const KILOLIB_BLANK_RAM: u64 = 110;
/// The flash below kilolib's bootloader (0x7000) and the ATmega328P's RAM,
/// less 512 bytes kept for the stack.
const FLASH: u64 = 0x7000;
const RAM_FOR_DATA: u64 = 2048 - 512;

#[test]
fn the_exported_program_compiles_for_the_atmega328p_within_its_flash_and_ram() {
    if !have("avr-gcc", "Debian: apt-get install gcc-avr avr-libc") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // A kilolib folder as the Makefile wants it: the header, and a library
    // of do-nothing definitions in build/kilolib.a.
    let lib = dir.path().join("kilolib");
    std::fs::create_dir_all(lib.join("build")).unwrap();
    std::fs::copy(here().join("kilolib.h"), lib.join("kilolib.h")).unwrap();
    let avr = ["-mmcu=atmega328p", "-Os", "-Wall", "-Werror", "-funsigned-char", "-fpack-struct", "-fshort-enums"];
    let run = |cmd: &mut Command| {
        let o = cmd.output().unwrap();
        assert!(
            o.status.success(),
            "{cmd:?}:\n{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        o
    };
    run(Command::new("avr-gcc").args(avr).arg("-c").arg(here().join("stub.c")).arg("-o").arg(lib.join("stub.o")));
    run(Command::new("avr-ar").arg("rcs").arg(lib.join("build/kilolib.a")).arg(lib.join("stub.o")));
    let blank = dir.path().join("blank.elf");
    run(Command::new("avr-gcc")
        .args(avr)
        .arg("-I")
        .arg(&lib)
        .arg(here().join("blank.c"))
        .arg(lib.join("build/kilolib.a"))
        .arg("-o")
        .arg(&blank));
    let (blank_flash, blank_ram) = avr_size(&blank);

    // One LUT, and a population of 50 (one LUT per kilo_uid).
    let pop = dir.path().join("pop.json");
    let one = "[0.5, 0.0, 0.0, 0.5, 1.0, 1.0, 0.2, 0.9, 0.6, 0.1, 0.0, 0.0, 0.7, 0.7, 0.3, 0.8, 0.9, 0.2, 0.1, 0.1]";
    let individuals: Vec<String> = (0..50).map(|i| format!(r#"{{"genes": {one}, "fitness": {i}}}"#)).collect();
    std::fs::write(&pop, format!(r#"{{"final_population": [{}]}}"#, individuals.join(", "))).unwrap();
    for (name, extra) in [("best", vec!["--best"]), ("all", vec![])] {
        let out = dir.path().join(name);
        let mut args =
            vec!["export", "kilolib", "exp1a-kilobot", "--lut", pop.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = kilobots(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let made = run(Command::new("make")
            .arg("-C")
            .arg(&out)
            .arg(format!("KILOLIB={}", lib.display()))
            .arg("CFLAGS_EXTRA=-Werror"));
        assert!(
            !String::from_utf8_lossy(&made.stderr).contains("warning"),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        assert!(out.join("build/main.hex").exists());
        let (flash, ram) = avr_size(&out.join("build/main.elf"));
        let (flash, ram) = (flash - blank_flash + KILOLIB_BLANK_FLASH, ram - blank_ram + KILOLIB_BLANK_RAM);
        eprintln!("{name}: about {flash} bytes of flash of {FLASH}, {ram} of RAM of {RAM_FOR_DATA} (with kilolib)");
        assert!(flash <= FLASH, "{name}: {flash} bytes of flash with kilolib, past the bootloader at {FLASH:#x}");
        assert!(ram <= RAM_FOR_DATA, "{name}: {ram} bytes of RAM with kilolib leave under 512 for the stack");
    }
}

#[test]
fn bad_input_gets_one_line_naming_it_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    std::fs::write(d("short.yaml"), format!("genes: {:?}\n", vec![0.5; 19])).unwrap();
    std::fs::write(d("good.yaml"), format!("genes: {:?}\n", vec![0.5; 20])).unwrap();
    std::fs::write(d("a_file"), "").unwrap();
    let cfg = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/exp1a.yaml")).unwrap();
    assert!(cfg.contains("range_mm: 100.0"));
    std::fs::write(d("odd_range.yaml"), cfg.replace("range_mm: 100.0", "range_mm: 99.5")).unwrap();
    std::fs::create_dir_all(d("taken")).unwrap();
    std::fs::write(dir.path().join("taken/main.c"), "/* mine */").unwrap();
    let out = d("out");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["exp1a".into(), "--lut".into(), d("short.yaml"), "--out".into(), out.clone()], "10 rows of left, right"),
        (
            vec![d("odd_range.yaml"), "--lut".into(), d("good.yaml"), "--out".into(), out.clone()],
            "comm.range_mm is 99.5",
        ),
        (
            vec!["exp1a".into(), "--lut".into(), d("good.yaml"), "--out".into(), format!("{}/robot", d("a_file"))],
            "cannot write",
        ),
        (vec!["exp1a".into(), "--lut".into(), d("good.yaml"), "--out".into(), d("taken")], "already holds main.c"),
        (vec!["exp1a".into(), "--lut".into(), d("missing.yaml"), "--out".into(), out.clone()], "cannot read"),
        (
            vec![
                "exp1a".into(),
                "--lut".into(),
                d("good.yaml"),
                "--far-spot-m".into(),
                "0".into(),
                "--out".into(),
                out.clone(),
            ],
            "--far-spot-m",
        ),
    ];
    for (args, says) in cases {
        let mut all = vec!["export", "kilolib"];
        all.extend(args.iter().map(String::as_str));
        let o = kilobots(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{all:?}: one line, not {err}");
        assert!(lines[0].contains(says), "{all:?}: `{}` should say {says}", lines[0]);
    }
    assert!(!Path::new(&out).exists(), "nothing written");
    assert_eq!(std::fs::read_to_string(dir.path().join("taken/main.c")).unwrap(), "/* mine */");
}

/// Placements per controller and simulator in the Kilombo cross-check.
const PLACEMENTS: usize = 20;

/// The share of the swarm within 0.2 m of the light at the end of each of
/// [`PLACEMENTS`] evaluations of the exported program in Kilombo (its
/// headless simulator, built from vendor/kilombo), robots at a Kilobot's
/// speed and turn rate, Kilombo's own placement and contacts; turning about
/// a rear leg as Kilombo does, or with `side_pivot` about a point at the
/// side of the body as ours does (Kilombo's leg angle set to 90 degrees in
/// a copy of its sources).
fn kilombo_shares(program: &Path, work: &Path, side_pivot: bool) -> Vec<f64> {
    let mut src = Path::new(env!("CARGO_MANIFEST_DIR")).join("vendor/kilombo/src");
    if side_pivot {
        let copy = work.join("src");
        std::fs::create_dir_all(&copy).unwrap();
        for f in std::fs::read_dir(&src).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, copy.join(f.file_name().unwrap())).unwrap();
        }
        let robot = copy.join("skilobot.c");
        let text = std::fs::read_to_string(&robot).unwrap();
        let rear = "bot->leg_angle = 125.5 * M_PI/180;";
        assert!(text.contains(rear), "Kilombo's leg angle is where it was");
        std::fs::write(&robot, text.replace(rear, "bot->leg_angle = 90.0 * M_PI/180;")).unwrap();
        src = copy;
    }
    let include = work.join("include");
    std::fs::create_dir_all(include.join("kilombo")).unwrap();
    for h in ["kilolib.h", "message.h", "message_crc.h", "params.h", "skilobot.h"] {
        std::fs::copy(src.join(h), include.join("kilombo").join(h)).unwrap();
    }
    std::fs::copy(src.join("kilombo.h"), include.join("kilombo.h")).unwrap();
    let bin = work.join("robots");
    let mut cc = Command::new("cc");
    cc.args(["-O2", "-std=gnu99", "-fcommon", "-DSKILO_HEADLESS", "-DKILOMBO", "-w"])
        .arg("-I")
        .arg(&src)
        .arg("-I")
        .arg(&include);
    cc.arg("-I").arg(program).arg(program.join("main.c"));
    for c in ["skilobot.c", "kbapi.c", "params.c", "stateio.c", "runsim.c", "neighbors.c", "distribution.c"] {
        cc.arg(src.join(c));
    }
    let o = cc.args(["-ljansson", "-lm", "-o"]).arg(&bin).output().unwrap();
    assert!(o.status.success(), "Kilombo with the exported program:\n{}", String::from_utf8_lossy(&o.stderr));
    (1..=PLACEMENTS)
        .map(|seed| {
            // 50 robots placed uniformly in the square inside the walls (1 m less a body), 5000 ticks of 0.1 s.
            let params = format!(
                r#"{{"botName": "robots", "randSeed": {seed}, "nBots": 50, "timeStep": 0.1, "simulationTime": 500,
                 "commsRadius": 100, "distanceNoise": 1.0, "displayWidth": 966, "displayHeight": 966,
                 "distributePercent": 1.0, "formation": "random", "GUI": 0, "storeHistory": 0,
                 "stateFileSteps": 0, "useGrid": 1, "speed": 10, "turnRate": 45}}"#
            );
            std::fs::write(work.join("kilombo.json"), params).unwrap();
            let o = Command::new(&bin).args(["-p", "kilombo.json"]).current_dir(work).output().unwrap();
            assert!(o.status.success(), "Kilombo run {seed}: {}", String::from_utf8_lossy(&o.stderr));
            let end: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(work.join("endstate.json")).unwrap()).unwrap();
            let bots = end["bot_states"].as_array().unwrap();
            assert_eq!(bots.len(), 50);
            let near = bots
                .iter()
                .filter(|b| {
                    let (x, y) = (b["x_position"].as_f64().unwrap(), b["y_position"].as_f64().unwrap());
                    (x * x + y * y).sqrt() <= 200.0
                })
                .count();
            near as f64 / 50.0
        })
        .collect()
}

/// The same share in our simulator, `kilobots evaluate` of the same LUT
/// on [`PLACEMENTS`] placements.
fn our_shares(experiment: &str, lut: &Path) -> Vec<f64> {
    let n = PLACEMENTS.to_string();
    let o = kilobots(&["evaluate", experiment, "--lut", lut.to_str().unwrap(), "--evaluations", &n, "--seed", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let shares: Vec<f64> =
        text.lines().skip(1).take(PLACEMENTS).map(|l| l.split_whitespace().nth(3).unwrap().parse().unwrap()).collect();
    assert_eq!(shares.len(), PLACEMENTS, "{text}");
    shares
}

fn mean_and_interval(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (mean, 2.093 * sd / n.sqrt()) // t(0.975, 19)
}

/// The share of a uniform swarm within 0.2 m of the centre light: a disc
/// of 0.2 m in the square the centres can reach (1 m less a body).
const CHANCE: f64 = std::f64::consts::PI * 0.2 * 0.2 / (0.967 * 0.967);
/// How far apart the two simulators' mean shares may be (docs/reality-gap/):
/// with Kilombo's own turning geometry, and with both turning alike.
const MARGIN: f64 = 0.25;
const MARGIN_ALIKE: f64 = 0.08;

#[test]
fn an_exported_lut_gathers_robots_at_the_light_in_kilombo_as_in_our_simulator() {
    if !have("cc", "a C compiler") {
        return;
    }
    let jansson = Command::new("cc")
        .args(["-E", "-x", "c", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .and_then(|mut c| {
            c.stdin.take().unwrap().write_all(b"#include <jansson.h>\n")?;
            c.wait()
        });
    if !jansson.is_ok_and(|s| s.success()) {
        graph::skip("needs Jansson's headers for Kilombo (Debian: apt-get install libjansson-dev)");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    // The paper's hand-made LUT drives in arcs, which Kilobot motion makes
    // straight lines to the walls: below chance in both. The two LUTs made
    // for Kilobot motion gather robots above chance in both.
    let luts = [
        ("hand_made_phototaxis.yaml", false),
        ("hand_made_kilobot_phototaxis.yaml", true),
        ("exp1a_kilobot_evolved.yaml", true),
    ];
    for (i, (name, gathers)) in luts.into_iter().enumerate() {
        let lut = root.join("examples/luts").join(name);
        let program = dir.path().join(format!("program{i}"));
        let o = kilobots(&[
            "export",
            "kilolib",
            "exp1a-kilobot",
            "--lut",
            lut.to_str().unwrap(),
            "--out",
            program.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let work = dir.path().join(format!("kilombo{i}"));
        std::fs::create_dir_all(&work).unwrap();
        let (theirs, their_ci) = mean_and_interval(&kilombo_shares(&program, &work, false));
        let alike = dir.path().join(format!("kilombo-side{i}"));
        std::fs::create_dir_all(&alike).unwrap();
        let (side, _) = mean_and_interval(&kilombo_shares(&program, &alike, true));
        let (ours, our_ci) = mean_and_interval(&our_shares("exp1a-kilobot", &lut));
        eprintln!(
            "{name}: within 0.2 m of the light, Kilombo {theirs:.3} +- {their_ci:.3} (turning about a point at the side: {side:.3}), kilobots {ours:.3} +- {our_ci:.3} (chance {CHANCE:.3})"
        );
        assert!(
            (theirs - ours).abs() <= MARGIN,
            "{name}: Kilombo {theirs:.3}, kilobots {ours:.3}: more than {MARGIN} apart"
        );
        assert!(
            (side - ours).abs() <= MARGIN_ALIKE,
            "{name}: Kilombo turning as ours does {side:.3}, kilobots {ours:.3}: more than {MARGIN_ALIKE} apart"
        );
        if gathers {
            assert!(ours - our_ci > CHANCE && theirs - their_ci > CHANCE, "{name}: at chance in one of them");
        } else {
            assert!(ours + our_ci < CHANCE && theirs + their_ci < CHANCE, "{name}: above chance in one of them");
        }
    }
}
