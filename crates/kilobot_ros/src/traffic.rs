//! One tick's messages, built in one place: what the simulator node
//! publishes and what the embedded run's bag writer ([`crate::record`])
//! writes are the same values by construction, in the same order: the
//! world's state ([`tick_state`]: /clock, poses, lights, and markers every
//! [`MARKERS_EVERY`] ticks), then each robot's readings and command.

use kilobot_controller::{MotorCommand, Sensors};
use kilobot_msgs as wire;
use kilobot_sim::{Simulation, cluster_labels};

/// Markers go out at every evaluation tick divisible by this (poses,
/// lights and /clock at every tick).
pub const MARKERS_EVERY: u64 = 10;

/// The world at one tick, as the simulator publishes it, in publishing order.
#[derive(Clone, Debug, PartialEq)]
pub struct TickState {
    pub clock: wire::Clock,
    pub poses: wire::PoseArray,
    pub lights: wire::Lights,
    /// At ticks divisible by [`MARKERS_EVERY`] only.
    pub markers: Option<wire::MarkerArray>,
}

/// `sim` as it is now, stamped with the global tick `tick` (the
/// simulator's clock, which never goes back across evaluations).
pub fn tick_state(sim: &Simulation, tick: u64) -> TickState {
    let stamp = wire::Time::of_tick(tick, sim.config().tick_s);
    let header = header(stamp.clone());
    TickState {
        poses: poses(sim, &header),
        lights: lights(sim, tick),
        markers: sim.tick().is_multiple_of(MARKERS_EVERY).then(|| markers(sim, &header)),
        clock: wire::Clock { clock: stamp },
    }
}

/// A robot's light reading at global tick `tick`.
pub fn light_reading(tick: u64, s: &Sensors) -> wire::LightReading {
    wire::LightReading { tick, light: s.light }
}

/// A robot's neighbour distances at global tick `tick`.
pub fn neighbours(tick: u64, s: &Sensors) -> wire::Neighbours {
    wire::Neighbours { tick, distances_mm: s.distances().to_vec() }
}

/// A robot's motor command for global tick `tick`.
pub fn motor_command(tick: u64, c: &MotorCommand) -> wire::MotorCommand {
    wire::MotorCommand { tick, left: c.left, right: c.right }
}

/// Every robot's readings at global tick `tick` in one message (the swarm
/// fast path): the same values [`light_reading`] and [`neighbours`] give
/// robot by robot.
pub fn swarm_readings(tick: u64, sensors: &[Sensors], out: &mut wire::SwarmReadings) {
    out.tick = tick;
    out.light.clear();
    out.neighbour_counts.clear();
    out.distances_mm.clear();
    for s in sensors {
        out.light.push(s.light);
        out.neighbour_counts.push(s.distances().len() as u32);
        out.distances_mm.extend_from_slice(s.distances());
    }
}

/// Why a swarm message cannot be read as it says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SwarmLayoutError {
    #[error("its arrays have different lengths")]
    Lengths,
    #[error("it names robot {0}, which this graph does not have")]
    UnknownRobot(u32),
    #[error("it names robot {0} twice")]
    Repeated(u32),
}

/// Each robot's readings out of a [`wire::SwarmReadings`], robot i at index i:
/// what its own light and neighbours topics carry. A robot that heard more
/// than a Kilobot can hear is cut to the first distances.
pub fn readings_of(m: &wire::SwarmReadings) -> Result<Vec<Sensors>, SwarmLayoutError> {
    let total: u64 = m.neighbour_counts.iter().map(|&c| c as u64).sum();
    if m.light.len() != m.neighbour_counts.len() || total != m.distances_mm.len() as u64 {
        return Err(SwarmLayoutError::Lengths);
    }
    let mut at = 0;
    Ok(m.light
        .iter()
        .zip(&m.neighbour_counts)
        .map(|(&light, &c)| {
            let heard = &m.distances_mm[at..at + c as usize];
            at += c as usize;
            Sensors::new(light, &heard[..heard.len().min(kilobot_controller::MAX_MESSAGES)])
        })
        .collect())
}

/// The (robot, command) pairs of a [`wire::SwarmCommands`] of a graph of
/// `robots` robots, checked: equal lengths, known robots, none twice.
pub fn commands_of(m: &wire::SwarmCommands, robots: usize) -> Result<Vec<(usize, MotorCommand)>, SwarmLayoutError> {
    if m.robots.len() != m.left.len() || m.robots.len() != m.right.len() {
        return Err(SwarmLayoutError::Lengths);
    }
    let mut seen = vec![false; robots];
    let mut out = Vec::with_capacity(m.robots.len());
    for ((&r, &left), &right) in m.robots.iter().zip(&m.left).zip(&m.right) {
        let i = r as usize;
        if i >= robots {
            return Err(SwarmLayoutError::UnknownRobot(r));
        }
        if std::mem::replace(&mut seen[i], true) {
            return Err(SwarmLayoutError::Repeated(r));
        }
        out.push((i, MotorCommand { left, right }));
    }
    Ok(out)
}

/// The frame every pose and marker is in.
pub const FRAME: &str = "arena";

pub fn header(stamp: wire::Time) -> wire::Header {
    wire::Header { stamp, frame_id: FRAME.into() }
}

/// A planar pose as a 3-D pose: rotation theta about z.
pub fn pose(x: f64, y: f64, z: f64, theta: f64) -> wire::Pose {
    let (s, c) = (theta / 2.0).sin_cos();
    wire::Pose { position: wire::Point { x, y, z }, orientation: wire::Quaternion { x: 0.0, y: 0.0, z: s, w: c } }
}

/// Every robot's pose, robot i at index i.
pub fn poses(sim: &Simulation, header: &wire::Header) -> wire::PoseArray {
    wire::PoseArray {
        header: header.clone(),
        poses: sim.poses().iter().map(|p| pose(p.x, p.y, 0.0, p.theta)).collect(),
    }
}

/// The lights of the current tick.
pub fn lights(sim: &Simulation, tick: u64) -> wire::Lights {
    let height = sim.config().light.height_m;
    wire::Lights {
        tick,
        positions: sim.lights().iter().map(|l| wire::Point { x: l.x, y: l.y, z: height }).collect(),
        on: sim.lights().iter().map(|l| l.on).collect(),
    }
}

fn palette(cluster: usize) -> wire::ColorRGBA {
    const C: [(f32, f32, f32); 6] = [
        (0.12, 0.47, 0.71),
        (1.0, 0.5, 0.05),
        (0.17, 0.63, 0.17),
        (0.84, 0.15, 0.16),
        (0.58, 0.4, 0.74),
        (0.55, 0.34, 0.29),
    ];
    let (r, g, b) = C[cluster % C.len()];
    wire::ColorRGBA { r, g, b, a: 1.0 }
}

/// Robots as cylinders coloured by cluster (ns "robots", id i), lights as
/// spheres, yellow when on (ns "lights").
pub fn markers(sim: &Simulation, header: &wire::Header) -> wire::MarkerArray {
    let cfg = sim.config();
    let labels = cluster_labels(sim.poses(), 0.1, cfg.arena.size_m);
    let d = 2.0 * cfg.robots.radius_m;
    // Sized for the lights too: growing it for them copied 5000 robots'
    // markers into a buffer twice as big (2 MB of the peak with a bag).
    let mut markers = Vec::with_capacity(sim.poses().len() + sim.lights().len());
    markers.extend(sim.poses().iter().zip(&labels).enumerate().map(|(i, (p, &c))| wire::Marker {
        header: header.clone(),
        ns: "robots".into(),
        id: i as i32,
        r#type: wire::Marker::CYLINDER,
        action: wire::Marker::ADD,
        pose: pose(p.x, p.y, 0.01, p.theta),
        scale: wire::Vector3 { x: d, y: d, z: 0.02 },
        color: palette(c),
        ..Default::default()
    }));
    for (i, l) in sim.lights().iter().enumerate() {
        let color = if l.on {
            wire::ColorRGBA { r: 1.0, g: 0.8, b: 0.0, a: 1.0 }
        } else {
            wire::ColorRGBA { r: 0.4, g: 0.4, b: 0.4, a: 1.0 }
        };
        markers.push(wire::Marker {
            header: header.clone(),
            ns: "lights".into(),
            id: i as i32,
            r#type: wire::Marker::SPHERE,
            action: wire::Marker::ADD,
            pose: pose(l.x, l.y, cfg.light.height_m, 0.0),
            scale: wire::Vector3 { x: 0.04, y: 0.04, z: 0.04 },
            color,
            ..Default::default()
        });
    }
    wire::MarkerArray { markers }
}

/// The walls as one closed line strip, for RViz and Foxglove.
pub fn arena(size_m: f64) -> wire::MarkerArray {
    let h = size_m / 2.0;
    let corner = |x: f64, y: f64| wire::Point { x, y, z: 0.0 };
    wire::MarkerArray {
        markers: vec![wire::Marker {
            header: header(wire::Time::default()),
            ns: "arena".into(),
            id: 0,
            r#type: wire::Marker::LINE_STRIP,
            action: wire::Marker::ADD,
            pose: pose(0.0, 0.0, 0.0, 0.0),
            scale: wire::Vector3 { x: 0.01, y: 0.0, z: 0.0 },
            color: wire::ColorRGBA { r: 0.2, g: 0.2, b: 0.2, a: 1.0 },
            points: vec![corner(-h, -h), corner(h, -h), corner(h, h), corner(-h, h), corner(-h, -h)],
            ..Default::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swarm_readings_carry_what_the_robot_topics_carry() {
        let sensors = [Sensors::new(0.5, &[40.0, 61.5]), Sensors::alone(0.25), Sensors::new(1.0, &[33.0])];
        let mut m = wire::SwarmReadings::default();
        swarm_readings(7, &sensors, &mut m);
        assert_eq!(m.neighbour_counts, [2, 0, 1]);
        let back = readings_of(&m).unwrap();
        for (s, b) in sensors.iter().zip(&back) {
            assert_eq!(light_reading(7, s), light_reading(7, b));
            assert_eq!(neighbours(7, s), neighbours(7, b));
        }
        m.distances_mm.pop();
        assert_eq!(readings_of(&m), Err(SwarmLayoutError::Lengths));
    }

    #[test]
    fn swarm_commands_are_checked_before_they_count() {
        let m = |robots: Vec<u32>| wire::SwarmCommands {
            tick: 1,
            left: vec![0.5; robots.len()],
            right: vec![1.0; robots.len()],
            robots,
        };
        assert_eq!(commands_of(&m(vec![2, 0]), 3).unwrap()[0], (2, MotorCommand { left: 0.5, right: 1.0 }));
        assert_eq!(commands_of(&m(vec![3]), 3), Err(SwarmLayoutError::UnknownRobot(3)));
        assert_eq!(commands_of(&m(vec![1, 1]), 3), Err(SwarmLayoutError::Repeated(1)));
        let mut short = m(vec![0, 1]);
        short.left.pop();
        assert_eq!(commands_of(&short, 3), Err(SwarmLayoutError::Lengths));
    }
}
