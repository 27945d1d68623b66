//! The light model of MODEL.md §3: ARGoS's Kilobot light sensor, by default
//! without its orientation factor.

use crate::config::LightConfig;
use crate::physics::Pose;
use std::f64::consts::PI;

/// A point light at floor position (x, y), on or off. Its height and
/// intensity are the same for every light ([`LightConfig`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub x: f64,
    pub y: f64,
    pub on: bool,
}

/// The noiseless normalised reading r = L / 1024 in `[0, 1]` at a robot's pose, with
/// L = 1024 * sum over lights that are on of exp(-2 d / I), d the 3-D
/// distance from the sensor (at the robot's centre) to the light.
#[inline]
pub fn light_reading(pose: &Pose, lights: &[Light], cfg: &LightConfig) -> f64 {
    let mut sum = 0.0;
    for l in lights.iter().filter(|l| l.on) {
        let (dx, dy) = (l.x - pose.x, l.y - pose.y);
        let mut contribution = exponent(dx, dy, cfg).exp();
        if cfg.orientation_factor {
            let sensor = pose.theta + cfg.sensor_angle_deg.to_radians();
            let dtheta = (dy.atan2(dx) - sensor + PI).rem_euclid(2.0 * PI) - PI;
            contribution *= 1.0 - dtheta.abs() / PI;
        }
        sum += contribution;
    }
    sum.clamp(0.0, 1.0)
}

/// `-2 d / I` of a light (dx, dy) away on the floor, d the 3-D distance to it.
#[inline(always)]
fn exponent(dx: f64, dy: f64, cfg: &LightConfig) -> f64 {
    -2.0 * (dx * dx + dy * dy + cfg.height_m * cfg.height_m).sqrt() / cfg.intensity
}

/// [`light_reading`] at every pose, into `readings` (one per pose), the
/// same readings bit for bit: each robot's sum still adds its lights in
/// order, starting from 0. Light by light over all robots, the exponent's
/// argument in a loop of its own (which vectorises) and then the `exp`
/// calls in a tight loop. `args` is scratch room of the same length.
/// Inlined into the sensing of a tick, so that its x86-64-v3 copy
/// ([`crate::isa`]) holds this pass too.
#[inline(always)]
pub(crate) fn light_readings(
    poses: &[Pose],
    lights: &[Light],
    cfg: &LightConfig,
    readings: &mut [f64],
    args: &mut [f64],
) {
    assert!(readings.len() == poses.len() && args.len() == poses.len(), "one reading per pose");
    if cfg.orientation_factor {
        for (r, p) in readings.iter_mut().zip(poses) {
            *r = light_reading(p, lights, cfg);
        }
        return;
    }
    readings.fill(0.0);
    for l in lights.iter().filter(|l| l.on) {
        for (a, p) in args.iter_mut().zip(poses) {
            *a = exponent(l.x - p.x, l.y - p.y, cfg);
        }
        for (r, a) in readings.iter_mut().zip(args.iter()) {
            *r += a.exp();
        }
    }
    for r in readings.iter_mut() {
        *r = r.clamp(0.0, 1.0);
    }
}

/// Planar distance from (x, y) to the nearest light that is on; when every
/// light is off, to the nearest light at all (so the metric stays defined).
pub fn nearest_light_distance(x: f64, y: f64, lights: &[Light]) -> f64 {
    let any_on = lights.iter().any(|l| l.on);
    lights.iter().filter(|l| l.on || !any_on).map(|l| (l.x - x).hypot(l.y - y)).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn config(orientation_factor: bool) -> LightConfig {
        LightConfig { height_m: 0.1, intensity: 0.7, orientation_factor, sensor_angle_deg: 100.0 }
    }

    #[test]
    fn all_readings_at_once_equal_each_reading_alone() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let poses: Vec<Pose> = (0..37)
            .map(|_| Pose {
                x: rng.random_range(-0.5..0.5),
                y: rng.random_range(-0.5..0.5),
                theta: rng.random_range(-3.0..3.0),
            })
            .collect();
        let lit = |x, y, on| Light { x, y, on };
        // Bright enough together to be clamped at 1 near them; one off.
        let sets =
            [vec![], vec![lit(0.0, 0.0, true)], vec![lit(0.1, 0.0, true), lit(-0.3, 0.2, false), lit(0.1, 0.05, true)]];
        for lights in &sets {
            for orientation in [false, true] {
                let cfg = config(orientation);
                let (mut readings, mut args) = (vec![f64::NAN; poses.len()], vec![0.0; poses.len()]);
                light_readings(&poses, lights, &cfg, &mut readings, &mut args);
                for (p, r) in poses.iter().zip(&readings) {
                    assert_eq!(
                        r.to_bits(),
                        light_reading(p, lights, &cfg).to_bits(),
                        "{} lights, {orientation}",
                        lights.len()
                    );
                }
            }
        }
        let (mut readings, mut args) = (vec![0.0; poses.len()], vec![0.0; poses.len()]);
        light_readings(&poses, &sets[2], &config(false), &mut readings, &mut args);
        assert!(readings.contains(&1.0) && readings.iter().any(|&r| r < 1.0), "some readings clamped, some not");
    }
}
