//! Light scenarios: where the lights are and which are on, tick by tick.
//!
//! A scenario is the experiment hook of MODEL.md §3 (ARGoS's loop functions): the
//! stepper asks it for the lights of each tick and knows nothing else of it.

use crate::config::{ConfigError, check};
use crate::light::Light;
use serde::{Deserialize, Serialize};

/// The light schedule of an experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Scenario {
    /// One light that never moves (Exp 1a, 1b: at the centre).
    Centre {
        /// Position (x, y) in metres.
        light: [f64; 2],
    },
    /// Two lights; light `off_light` switches off at tick `off_tick` (Exp 2a).
    TwoCornersOneOff {
        lights: [[f64; 2]; 2],
        /// Index (0 or 1) of the light that switches off.
        off_light: usize,
        /// First tick at which that light is off.
        off_tick: u64,
    },
    /// One light moving at constant speed from `from` (tick 0) to `to` (last tick) (Exp 2b).
    Moving { from: [f64; 2], to: [f64; 2] },
}

impl Scenario {
    /// How many lights the scenario has (on or off).
    pub fn light_count(&self) -> usize {
        match self {
            Scenario::Centre { .. } | Scenario::Moving { .. } => 1,
            Scenario::TwoCornersOneOff { .. } => 2,
        }
    }

    /// Writes the lights of `tick` of an evaluation of `ticks` ticks into `out`.
    pub fn lights_at(&self, tick: u64, ticks: u64, out: &mut Vec<Light>) {
        out.clear();
        match self {
            Scenario::Centre { light } => out.push(Light { x: light[0], y: light[1], on: true }),
            Scenario::TwoCornersOneOff { lights, off_light, off_tick } => {
                for (i, p) in lights.iter().enumerate() {
                    out.push(Light { x: p[0], y: p[1], on: i != *off_light || tick < *off_tick });
                }
            }
            Scenario::Moving { from, to } => {
                let s = if ticks > 1 { tick.min(ticks - 1) as f64 / (ticks - 1) as f64 } else { 0.0 };
                out.push(Light { x: from[0] + s * (to[0] - from[0]), y: from[1] + s * (to[1] - from[1]), on: true });
            }
        }
    }

    /// Checks that every light lies inside an arena of side `arena_m`.
    pub fn validate(&self, arena_m: f64, _ticks: u64) -> Result<(), ConfigError> {
        let inside = |p: &[f64; 2], field: &str| {
            let h = arena_m / 2.0;
            check(p.iter().all(|c| c.is_finite() && c.abs() <= h), field, || {
                format!("light at ({}, {}) must lie inside the arena, |x|, |y| <= {h} m", p[0], p[1])
            })
        };
        match self {
            Scenario::Centre { light } => inside(light, "light"),
            Scenario::TwoCornersOneOff { lights, off_light, .. } => {
                inside(&lights[0], "lights[0]")?;
                inside(&lights[1], "lights[1]")?;
                check(*off_light < 2, "off_light", || format!("must be 0 or 1, got {off_light}"))
            }
            Scenario::Moving { from, to } => {
                inside(from, "from")?;
                inside(to, "to")
            }
        }
    }
}
