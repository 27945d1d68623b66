//! Evolved LUT controllers as kilolib programs, for real Kilobots.
//!
//! [`Program`] holds what a robot needs: the situation index of a setting
//! (MODEL.md §5), one or more LUTs, the light the experiment was evolved
//! under and its control period. [`Program::files`] writes it as a kilolib
//! program, `main.c`, with a `Makefile` for kilolib's AVR build and a
//! `kilombo_world.h` that puts the experiment's arena and lights around it in
//! Kilombo. The C code computes the situation row in exact integer
//! arithmetic, so for integer inputs (a light reading in 1/1024, distances
//! in whole mm) it picks the row [`SituationIndex::row`] picks, and it
//! drives that row as MODEL.md §10's Kilobot motion does
//! ([`MotorCommand::kilobot_motors`]).
//!
//! Everything here is text: nothing is compiled or run.

use kilobot_controller::{
    DistanceAggregate, LUT_ROWS, LightTerm, Lut, MAX_MESSAGES, MotorCommand, NegativeLight, SituationIndex, Task,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// kilolib's clock: `kilo_ticks` advances about 31 times a second (timer 0
/// at 8 MHz / 1024, every 255 counts).
pub const KILO_TICKS_PER_S: f64 = 8_000_000.0 / 1024.0 / 255.0;
/// kilolib's message timer counts 7812.5 cycles a second; `kilo_tx_period`
/// is in these.
pub const MESSAGE_CYCLES_PER_S: f64 = 8_000_000.0 / 1024.0;
/// The most LUTs one program carries (10 bytes of flash each).
pub const MAX_LUTS: usize = 1024;

/// Where the light calibration's two reference spots are, and what the
/// model reads there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightModel {
    /// The light's height above the floor, m (MODEL.md §3).
    pub height_m: f64,
    /// Its intensity I in `1024 exp(-2 d / I)`.
    pub intensity: f64,
    /// The far reference spot: this far from the point under the light, m.
    pub far_m: f64,
}

impl LightModel {
    /// The model's noiseless reading of one light, in 1/1024 (0..=1024),
    /// at `floor_m` from the point under it, rounded to the nearest.
    pub fn reading_q10(&self, floor_m: f64) -> u16 {
        let d = (floor_m * floor_m + self.height_m * self.height_m).sqrt();
        (1024.0 * (-2.0 * d / self.intensity).exp()).round().clamp(0.0, 1024.0) as u16
    }
}

/// A kilolib program of one or more LUTs under one situation index.
#[derive(Clone, Debug)]
pub struct Program {
    /// One line naming what the program was made from (the comment at its top).
    pub source: String,
    /// The setting's name (for the comments).
    pub setting: String,
    pub index: SituationIndex,
    /// The nearest messages a step keeps (`comm.max_messages`).
    pub max_messages: usize,
    /// Robot `kilo_uid` runs `luts[kilo_uid % luts.len()]`.
    pub luts: Vec<Lut>,
    pub light: LightModel,
    /// The model's control period, s (`sim.tick_s`).
    pub tick_s: f64,
    /// The world around the program in Kilombo.
    pub world: KilomboWorld,
}

/// The arena and lights of an experiment, for Kilombo's callbacks.
#[derive(Clone, Debug, PartialEq)]
pub struct KilomboWorld {
    /// Side of the square walled arena centred on (0, 0), m.
    pub arena_m: f64,
    /// A robot's radius, m (the walls keep its centre this far inside).
    pub radius_m: f64,
    /// Every light, with when it is on.
    pub lights: Vec<KilomboLight>,
    /// The evaluation's length in ticks (a moving light reaches its end at the last).
    pub ticks: u64,
    /// The light noise of MODEL.md §4: the share of readings that get
    /// U(-a, a) added, and a (on the reading in [0, 1]).
    pub noise_probability: f64,
    pub noise_amplitude: f64,
}

/// One light of [`KilomboWorld`]: at `from` at tick 0, at `to` at the
/// last tick, moving in a straight line (equal for a light that stands),
/// on until tick `off_tick` (never when `None`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KilomboLight {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub off_tick: Option<u64>,
}

/// Why a program cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("no LUT to export")]
    NoLut,
    #[error("{0} LUTs: one program carries at most {MAX_LUTS} (10 bytes of flash each)")]
    TooManyLuts(usize),
    #[error(
        "comm.range_mm is {0}: a Kilobot measures distances in whole millimetres up to 255 (estimate_distance), so the range must be a whole number from 1 to 255"
    )]
    Range(f64),
    #[error("comm.max_messages is {0}: a Kilobot program keeps 1 to {MAX_MESSAGES}")]
    MaxMessages(usize),
    #[error(
        "the index's lowest value is {0} mm: the program needs it in whole 1/1024 mm (robots.radius_m a multiple of 1/2048 mm)"
    )]
    LowestValue(f64),
    #[error(
        "sim.tick_s is {0} s: a Kilobot steps in kilo_ticks of 1/31 s and sends at most every 8.3 s, so the tick must be from 0.033 to 8.3 s"
    )]
    Tick(f64),
    #[error("the light's height {height} m and intensity {intensity} must be positive numbers")]
    Light { height: f64, intensity: f64 },
    #[error("cannot write {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

/// The files of an exported program, in the order they are written.
pub const FILES: [&str; 3] = ["main.c", "Makefile", "kilombo_world.h"];

impl Program {
    /// The program's files, each `(name, text)`, in [`FILES`]' order.
    pub fn files(&self) -> Result<Vec<(&'static str, String)>, ExportError> {
        Ok(vec![
            ("main.c", self.main_c()?),
            ("Makefile", fill(include_str!("Makefile.in"), &[("TITLE", self.title())])),
            ("kilombo_world.h", self.world.header(&self.light, self.tick_s)),
        ])
    }

    /// Writes [`Program::files`] into `dir` (made if missing); returns the paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
        let files = self.files()?;
        std::fs::create_dir_all(dir).map_err(|source| ExportError::Write { path: dir.to_path_buf(), source })?;
        let mut written = Vec::new();
        for (name, text) in files {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|source| ExportError::Write { path: path.clone(), source })?;
            written.push(path);
        }
        Ok(written)
    }

    fn title(&self) -> String {
        let luts = match self.luts.len() {
            1 => "one LUT on every robot".to_string(),
            n => format!("{n} LUTs, robot kilo_uid runs LUT kilo_uid % {n}"),
        };
        format!("An evolved Kilobot controller, setting {}: {luts}.", self.setting)
    }

    fn main_c(&self) -> Result<String, ExportError> {
        let ix = &self.index;
        match self.luts.len() {
            0 => return Err(ExportError::NoLut),
            n if n > MAX_LUTS => return Err(ExportError::TooManyLuts(n)),
            _ => {}
        }
        let range = ix.range_mm;
        if !(range.fract() == 0.0 && (1.0..=255.0).contains(&range)) {
            return Err(ExportError::Range(range));
        }
        if !(1..=MAX_MESSAGES).contains(&self.max_messages) {
            return Err(ExportError::MaxMessages(self.max_messages));
        }
        let low_q10 = ix.lowest_value * 1024.0;
        if !(low_q10.is_finite() && (low_q10 - low_q10.round()).abs() < 1e-6 && low_q10 >= 0.0) {
            return Err(ExportError::LowestValue(ix.lowest_value));
        }
        let control_ticks = (self.tick_s * KILO_TICKS_PER_S).round();
        let message_period = (self.tick_s * MESSAGE_CYCLES_PER_S).round();
        if !(self.tick_s.is_finite() && control_ticks >= 1.0 && message_period <= u16::MAX as f64) {
            return Err(ExportError::Tick(self.tick_s));
        }
        let l = &self.light;
        if !(l.height_m > 0.0 && l.intensity > 0.0) {
            return Err(ExportError::Light { height: l.height_m, intensity: l.intensity });
        }
        let flag = |b: bool| if b { "1" } else { "0" }.to_string();
        let (near, far) = (l.reading_q10(0.0), l.reading_q10(l.far_m));
        let alone = match ix.alone {
            kilobot_controller::Alone::Worst => ix.dist_max(),
            kilobot_controller::Alone::Range => range,
        };
        let mut rows = String::new();
        for (i, lut) in self.luts.iter().enumerate() {
            let bytes: Vec<String> = (1..=LUT_ROWS).map(|k| motor_byte(lut.row(k)).to_string()).collect();
            let speeds: Vec<String> =
                lut.genes().chunks(2).map(|p| format!("({}, {})", short(p[0]), short(p[1]))).collect();
            let _ = writeln!(rows, "    /* LUT {i}: {} */", speeds.join(" "));
            let _ = writeln!(rows, "    {{{}}},", bytes.join(", "));
        }
        let lut_note = match self.luts.len() {
            1 => "Every robot runs LUT 0.".to_string(),
            n => format!(
                "Robot kilo_uid runs LUT kilo_uid % {n}: give the robots uids 0 to {} for the run's robots 0 to {}.",
                n - 1,
                n - 1
            ),
        };
        Ok(fill(
            include_str!("main.c.in"),
            &[
                ("TITLE", self.title()),
                ("SOURCE", self.source.clone()),
                ("SETTING", self.setting.clone()),
                ("FAR_CM", short(100.0 * l.far_m)),
                ("LIGHT_DESC", format!("{} m above the floor, intensity {}", short(l.height_m), short(l.intensity))),
                ("MODEL_NEAR", near.to_string()),
                ("MODEL_FAR", far.to_string()),
                ("TASK_NEGATIVE", flag(ix.task == Task::Negative)),
                (
                    "LIGHT_TERM",
                    match ix.light {
                        LightTerm::Original => "0",
                        LightTerm::Normalised => "1",
                        LightTerm::Blind => "2",
                    }
                    .to_string(),
                ),
                ("DISTANCE_MEAN", flag(ix.distance == DistanceAggregate::Mean)),
                ("NEGATIVE_LINEAR", flag(ix.negative_light == NegativeLight::Linear)),
                ("RANGE_MM", short(range)),
                ("MAX_HEARD", self.max_messages.to_string()),
                ("DIST_ALONE", short(alone)),
                ("P_MAX_Q10", short(ix.max_value() * 1024.0)),
                ("P_LOW_Q10", short(low_q10.round())),
                ("CONTROL_TICKS", short(control_ticks)),
                ("CONTROL_MS", short((1000.0 * control_ticks / KILO_TICKS_PER_S).round())),
                ("TICK_S", short(self.tick_s)),
                ("MESSAGE_PERIOD", short(message_period)),
                ("LUT_NOTE", lut_note),
                ("LUT_COUNT", self.luts.len().to_string()),
                ("MOTOR_ROWS", rows.trim_end().to_string()),
            ],
        ))
    }
}

impl KilomboWorld {
    /// `kilombo_world.h`: Kilombo's lighting and walls callbacks for this
    /// world, and one message per robot per control step.
    fn header(&self, light: &LightModel, tick_s: f64) -> String {
        let mut lights = String::new();
        for (i, l) in self.lights.iter().enumerate() {
            let off = l.off_tick.map_or("-1".to_string(), |t| t.to_string());
            let _ = writeln!(
                lights,
                "    {{ {}, {}, {}, {}, {off} }}, /* light {i} */",
                short(1000.0 * l.from[0]),
                short(1000.0 * l.from[1]),
                short(1000.0 * l.to[0]),
                short(1000.0 * l.to[1]),
            );
        }
        fill(
            include_str!("kilombo_world.h.in"),
            &[
                ("ARENA_MM", short(1000.0 * self.arena_m)),
                ("RADIUS_MM", short(1000.0 * self.radius_m)),
                ("HEIGHT_MM", short(1000.0 * light.height_m)),
                ("INTENSITY", short(light.intensity)),
                ("TICK_S", short(tick_s)),
                ("NOISE_PROBABILITY", short(self.noise_probability)),
                ("NOISE_AMPLITUDE", short(self.noise_amplitude)),
                ("LAST_TICK", self.ticks.saturating_sub(1).to_string()),
                ("LIGHT_COUNT", self.lights.len().to_string()),
                ("LIGHTS", lights.trim_end().to_string()),
            ],
        )
    }
}

/// The motor byte of a row: bit 0 the left motor runs, bit 1 the right one
/// (MODEL.md §10).
pub fn motor_byte(cmd: MotorCommand) -> u8 {
    let (left, right) = cmd.kilobot_motors();
    left as u8 | (right as u8) << 1
}

/// A number as C and the comments write it: no trailing zeros.
fn short(v: f64) -> String {
    let s = format!("{v}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// Replaces every `@NAME@` of `template` with its value.
///
/// # Panics
/// If a placeholder is left without a value: the templates and this crate
/// disagree, a bug caught by any export.
fn fill(template: &str, values: &[(&str, String)]) -> String {
    let mut out = template.to_string();
    for (name, value) in values {
        out = out.replace(&format!("@{name}@"), value);
    }
    if let Some(left) = placeholder(&out) {
        panic!("template placeholder @{left}@ has no value");
    }
    out
}

/// The first `@NAME@` (capitals and underscores) left in `text`.
fn placeholder(text: &str) -> Option<&str> {
    text.split('@')
        .skip(1)
        .step_by(2)
        .find(|name| !name.is_empty() && name.chars().all(|c| c.is_ascii_uppercase() || c == '_'))
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_controller::Alone;

    fn program(luts: Vec<Lut>) -> Program {
        Program {
            source: "a test".into(),
            setting: "ND".into(),
            index: SituationIndex {
                task: Task::Positive,
                light: LightTerm::Normalised,
                distance: DistanceAggregate::Mean,
                range_mm: 100.0,
                alone: Alone::Worst,
                negative_light: NegativeLight::Inverse,
                lowest_value: 0.0,
            },
            max_messages: 4,
            luts,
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

    #[test]
    fn the_program_carries_the_setting_the_luts_and_the_timing() {
        let mut genes = vec![0.0; 20];
        genes[0] = 0.5; // row 1: left only
        genes[3] = 0.9; // row 2: right only
        genes[4] = 1.0;
        genes[5] = 0.7; // row 3: both
        let files = program(vec![Lut::from_genes(&genes).unwrap()]).files().unwrap();
        let main = &files[0].1;
        assert!(main.contains("#define LIGHT_TERM 1 "), "{main}");
        assert!(main.contains("#define DISTANCE_MEAN 1 "));
        assert!(main.contains("#define P_MAX_Q10 204800L"), "200 x 1024");
        assert!(main.contains("    {1, 2, 3, 0, 0, 0, 0, 0, 0, 0},"));
        assert!(main.contains("#define CONTROL_PERIOD_TICKS 3"), "0.1 s is 3 kilo_ticks");
        assert!(main.contains("#define MESSAGE_PERIOD 781"), "0.1 s of 7812.5 cycles");
        // 1024 exp(-0.2) = 838.4; at 0.5 m: 1024 exp(-2 sqrt(0.26)) = 369.4
        assert!(main.contains("#define LIGHT_MODEL_NEAR 838") && main.contains("#define LIGHT_MODEL_FAR 369"));
        assert!(!main.contains('@'), "every placeholder filled");
        assert!(files[2].1.contains("{ 0, 0, 0, 0, -1 }, /* light 0 */"), "{}", files[2].1);
    }

    #[test]
    fn settings_a_kilobot_cannot_run_are_refused_naming_the_value() {
        let lut = Lut::from_genes(&[0.5; 20]).unwrap();
        let refused = |change: &dyn Fn(&mut Program)| {
            let mut p = program(vec![lut.clone()]);
            change(&mut p);
            p.files().unwrap_err().to_string()
        };
        assert!(refused(&|p| p.luts.clear()).contains("no LUT"));
        assert!(refused(&|p| p.index.range_mm = 100.5).contains("comm.range_mm is 100.5"));
        assert!(refused(&|p| p.index.range_mm = 300.0).contains("up to 255"));
        assert!(refused(&|p| p.index.lowest_value = 0.1).contains("lowest value is 0.1 mm"));
        assert!(refused(&|p| p.tick_s = 0.01).contains("sim.tick_s is 0.01"));
        assert!(refused(&|p| p.tick_s = 10.0).contains("sim.tick_s is 10"));
        assert!(refused(&|p| p.luts = vec![lut.clone(); MAX_LUTS + 1]).contains("1025 LUTs"));
        // the contact distance of two Kilobots, 33 mm, is 33792 / 1024
        let mut p = program(vec![lut.clone()]);
        p.index.lowest_value = 33.0;
        assert!(p.files().unwrap()[0].1.contains("#define P_LOW_Q10 33792L"));
    }

    #[test]
    fn a_motor_byte_is_the_kilobot_motion_rule() {
        let byte = |left, right| motor_byte(MotorCommand { left, right });
        assert_eq!(
            [byte(0.0, 0.0), byte(0.5, 0.49), byte(0.2, 0.6), byte(1.0, 0.5), byte(f64::NAN, 1.0)],
            [0, 1, 2, 3, 2]
        );
    }
}
