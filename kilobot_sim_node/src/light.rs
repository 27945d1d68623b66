//! The light model of SPEC 3: ARGoS's Kilobot light sensor, by default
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
pub fn light_reading(pose: &Pose, lights: &[Light], cfg: &LightConfig) -> f64 {
    let mut sum = 0.0;
    for l in lights.iter().filter(|l| l.on) {
        let mut contribution = contribution(l, pose.x, pose.y, cfg);
        let (dx, dy) = (l.x - pose.x, l.y - pose.y);
        if cfg.orientation_factor {
            let sensor = pose.theta + cfg.sensor_angle_deg.to_radians();
            let dtheta = (dy.atan2(dx) - sensor + PI).rem_euclid(2.0 * PI) - PI;
            contribution *= 1.0 - dtheta.abs() / PI;
        }
        sum += contribution;
    }
    sum.clamp(0.0, 1.0)
}

/// [`light_reading`] of every robot at once, into `out` (one per pose). The
/// same numbers, bit for bit; without the orientation factor the loop runs
/// light by light over all robots, a tight loop that keeps the floating-point
/// units busy (the exponential was a quarter of a tick robot by robot).
pub fn light_readings(poses: &[Pose], lights: &[Light], cfg: &LightConfig, out: &mut [f64]) {
    assert_eq!(poses.len(), out.len(), "one reading per robot");
    if cfg.orientation_factor {
        for (r, p) in out.iter_mut().zip(poses) {
            *r = light_reading(p, lights, cfg);
        }
        return;
    }
    out.iter_mut().for_each(|r| *r = 0.0);
    for l in lights.iter().filter(|l| l.on) {
        for (r, p) in out.iter_mut().zip(poses) {
            *r += contribution(l, p.x, p.y, cfg);
        }
    }
    out.iter_mut().for_each(|r| *r = r.clamp(0.0, 1.0));
}

/// exp(-2 d / I) of one light at a sensor at (x, y), d the 3-D distance.
fn contribution(l: &Light, x: f64, y: f64, cfg: &LightConfig) -> f64 {
    let (dx, dy) = (l.x - x, l.y - y);
    let d = (dx * dx + dy * dy + cfg.height_m * cfg.height_m).sqrt();
    exp_nonpositive(-2.0 * d / cfg.intensity)
}

/// e^x for x <= 0 (the light model's only exponential), within 1 ulp of
/// libm's `exp` (tested), in plain IEEE arithmetic: no libm call, and the same
/// bits on every platform. x = k ln 2 + r with |r| <= ln 2 / 2, e^r by its
/// Taylor series to r^13 (truncation below 1e-17), times 2^k.
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    // ln 2 split so that k * LN2_HI is exact (fdlibm's constants).
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-01;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    // Adding and subtracting 1.5 * 2^52 rounds to the nearest integer.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    if x.is_nan() {
        return x;
    }
    if x < -708.0 {
        // Below e^-708 (3e-308) no light reading can tell the difference.
        return 0.0;
    }
    let k = (x * std::f64::consts::LOG2_E + ROUND) - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
        1.0 / 479001600.0,
        1.0 / 6227020800.0,
    ];
    // e^r = 1 + (r + r^2 P(r)): the small terms summed first, the 1 added
    // last. P by Estrin's scheme: independent pairs first, so that the terms
    // overlap in the pipeline.
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let pair = |i: usize| C[i] + C[i + 1] * r;
    let low = (pair(2) + pair(4) * r2) + (pair(6) + pair(8) * r2) * r4;
    let high = pair(10) + pair(12) * r2;
    let e_r = 1.0 + (r + r2 * (low + high * r8));
    // 2^k from its exponent bits; k is in [-1022, 0] here.
    e_r * f64::from_bits(((k as i64 + 1023) as u64) << 52)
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

    #[test]
    fn exponential_is_within_one_ulp_of_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -(i as f64) * 0.0035;
            let (ours, libm) = (exp_nonpositive(x), x.exp());
            let ulp = f64::from_bits(libm.to_bits() + 1) - libm;
            worst = worst.max((ours - libm).abs() / ulp);
        }
        assert!(worst <= 1.0, "worst error {worst} ulp");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-1000.0), 0.0);
        assert!(exp_nonpositive(-708.0) > 0.0 && (-708.1f64).exp() < 1e-307);
        assert!(exp_nonpositive(f64::NAN).is_nan());
    }

    #[test]
    fn all_at_once_equals_one_by_one() {
        let poses: Vec<Pose> = (0..40)
            .map(|i| Pose { x: (i as f64 * 0.37).sin() * 0.5, y: (i as f64 * 0.11).cos() * 0.5, theta: i as f64 })
            .collect();
        let lights = [
            Light { x: 0.0, y: 0.0, on: true },
            Light { x: 0.4, y: -0.4, on: true },
            Light { x: 0.1, y: 0.4, on: false },
        ];
        for orientation_factor in [false, true] {
            let cfg = LightConfig { height_m: 0.1, intensity: 1.0, orientation_factor, sensor_angle_deg: 100.0 };
            let mut all = vec![0.0; poses.len()];
            light_readings(&poses, &lights, &cfg, &mut all);
            for (p, r) in poses.iter().zip(&all) {
                assert_eq!(*r, light_reading(p, &lights, &cfg));
            }
        }
    }
}
