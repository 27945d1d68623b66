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
#[inline]
pub fn light_reading(pose: &Pose, lights: &[Light], cfg: &LightConfig) -> f64 {
    let mut sum = 0.0;
    for l in lights.iter().filter(|l| l.on) {
        let (dx, dy) = (l.x - pose.x, l.y - pose.y);
        let d = (dx * dx + dy * dy + cfg.height_m * cfg.height_m).sqrt();
        let mut contribution = (-2.0 * d / cfg.intensity).exp();
        if cfg.orientation_factor {
            let sensor = pose.theta + cfg.sensor_angle_deg.to_radians();
            let dtheta = (dy.atan2(dx) - sensor + PI).rem_euclid(2.0 * PI) - PI;
            contribution *= 1.0 - dtheta.abs() / PI;
        }
        sum += contribution;
    }
    sum.clamp(0.0, 1.0)
}

/// Planar distance from (x, y) to the nearest light that is on; when every
/// light is off, to the nearest light at all (so the metric stays defined).
pub fn nearest_light_distance(x: f64, y: f64, lights: &[Light]) -> f64 {
    let any_on = lights.iter().any(|l| l.on);
    lights.iter().filter(|l| l.on || !any_on).map(|l| (l.x - x).hypot(l.y - y)).fold(f64::INFINITY, f64::min)
}
