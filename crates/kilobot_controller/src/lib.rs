//! Kilobot controllers: what a robot computes from its own sensors.
//!
//! A controller sees only [`Sensors`] (one light reading and up to
//! [`MAX_MESSAGES`] neighbour distances) and answers a [`MotorCommand`]. It
//! never sees the physics, the other robots or the transport: the same
//! [`LutController`] runs inside the in-process evaluator and, later, inside a
//! ROS 2 node.
//!
//! The situation index of MODEL.md §5 lives here ([`SituationIndex`])
//! because both sides need it: the LUT controller picks its row with it, and
//! the simulator recomputes it from the readings it delivered to score the
//! fitness (MODEL.md §6), so a swapped-in controller cannot misreport its fitness.

mod index;
mod lut;

pub use index::{Alone, DistanceAggregate, IndexBins, LightTerm, NegativeLight, SituationIndex, Task};
pub use lut::{GENOME_LEN, LUT_ROWS, Lut, LutController, LutError};

/// The most neighbour messages a Kilobot hears in one tick (ARGoS `KILOBOT_MAX_RX`).
pub const MAX_MESSAGES: usize = 4;

/// What one robot perceives in one tick.
///
/// `light` is the normalised, possibly noisy, light reading in `[0, 1]`
/// (MODEL.md §4). `distances` are perceived centre-to-centre distances to
/// neighbours in millimetres, at most [`MAX_MESSAGES`] of them, in no
/// particular order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    pub light: f64,
    distances: [f64; MAX_MESSAGES],
    count: u8,
}

impl Sensors {
    /// A reading with no neighbour heard.
    pub const fn alone(light: f64) -> Self {
        Sensors { light, distances: [0.0; MAX_MESSAGES], count: 0 }
    }

    /// A reading with the given neighbour distances (mm).
    ///
    /// # Panics
    /// If more than [`MAX_MESSAGES`] distances are given: the radio model never
    /// delivers more, so this is a bug in the caller.
    pub fn new(light: f64, distances: &[f64]) -> Self {
        assert!(distances.len() <= MAX_MESSAGES, "a Kilobot hears at most {MAX_MESSAGES} messages a tick");
        let mut s = Sensors::alone(light);
        s.distances[..distances.len()].copy_from_slice(distances);
        s.count = distances.len() as u8;
        s
    }

    /// Adds one neighbour distance; returns false (and changes nothing) when full.
    #[inline]
    pub fn push_distance(&mut self, mm: f64) -> bool {
        if (self.count as usize) < MAX_MESSAGES {
            self.distances[self.count as usize] = mm;
            self.count += 1;
            true
        } else {
            false
        }
    }

    /// The perceived neighbour distances in millimetres.
    #[inline]
    pub fn distances(&self) -> &[f64] {
        &self.distances[..self.count as usize]
    }

    /// The neighbour distances, to be changed in place (a simulator adding noise).
    #[inline]
    pub fn distances_mut(&mut self) -> &mut [f64] {
        &mut self.distances[..self.count as usize]
    }
}

/// Left and right motor speeds, each in `[0, 1]` of the maximum wheel speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotorCommand {
    pub left: f64,
    pub right: f64,
}

/// Under Kilobot motion (MODEL.md §10) a motor runs when its value is at
/// least this, and is off otherwise.
pub const KILOBOT_MOTOR_ON: f64 = 0.5;

impl MotorCommand {
    pub const STOP: MotorCommand = MotorCommand { left: 0.0, right: 0.0 };

    /// Which of a Kilobot's two motors run for this command, (left, right),
    /// under Kilobot motion (MODEL.md §10): a value of [`KILOBOT_MOTOR_ON`]
    /// or more runs its motor; a NaN does not.
    #[inline]
    pub fn kilobot_motors(self) -> (bool, bool) {
        (self.left >= KILOBOT_MOTOR_ON, self.right >= KILOBOT_MOTOR_ON)
    }

    /// Clamps both speeds into `[0, 1]`; NaN becomes 0 (a robot with a broken
    /// command stands still rather than poisoning the physics).
    #[inline]
    pub fn sanitized(self) -> Self {
        let fix = |v: f64| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        MotorCommand { left: fix(self.left), right: fix(self.right) }
    }
}

/// A robot's brain: sensor readings in, motor command out, once per tick.
pub trait Controller {
    fn step(&mut self, sensors: &Sensors) -> MotorCommand;

    /// `Some` only for the paper's LUT controller, whose command is a pure
    /// function of its situation row: a simulator that has computed the row
    /// of the same readings under the same index (for the fitness, MODEL.md §6)
    /// may then look the command up instead of calling [`Controller::step`],
    /// which would compute the row again and give the same command. Every
    /// other controller keeps the default, `None`, and is always stepped.
    fn as_lut(&self) -> Option<&LutController> {
        None
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn step(&mut self, sensors: &Sensors) -> MotorCommand {
        (**self).step(sensors)
    }

    fn as_lut(&self) -> Option<&LutController> {
        (**self).as_lut()
    }
}
