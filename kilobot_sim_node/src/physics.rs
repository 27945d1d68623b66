//! Physics backends: differential drive, walls and robot-robot contacts.
//!
//! The simulator talks to a backend only through [`Physics`], so everything
//! above it (sensors, noise, radio, controllers, fitness) is shared by every
//! backend.

use crate::config::{PhysicsBackend, SimConfig};
use kilobot_controller_node::MotorCommand;
use rapier2d::prelude::*;

/// A robot's planar pose: centre (x, y) in metres, heading theta in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// A physics engine that moves disc robots with differential drive.
pub trait Physics: Send {
    /// Forgets all motion state and puts the robots at `poses`.
    fn reset(&mut self, poses: &[Pose]);
    /// Advances one control tick with the given motor commands (already in
    /// `[0, 1]`) and writes the new poses into `poses`.
    fn step(&mut self, commands: &[MotorCommand], poses: &mut [Pose]);
}

/// Builds the backend the config asks for.
pub fn backend(cfg: &SimConfig) -> Box<dyn Physics> {
    match cfg.physics.backend {
        PhysicsBackend::Rapier2d => Box::new(RapierPhysics::new(cfg)),
    }
}

/// Body velocity from wheel speeds: v along the heading, w counter-clockwise.
pub(crate) fn drive(cmd: &MotorCommand, max_speed: f64, wheelbase: f64) -> (f64, f64) {
    let (vl, vr) = (cmd.left * max_speed, cmd.right * max_speed);
    ((vl + vr) / 2.0, (vr - vl) / wheelbase)
}

/// rapier2d: each robot a dynamic ball, the walls four fixed cuboids, no gravity
/// (the view is from above). Every substep the drive sets each body's linear
/// and angular velocity, and rapier's contact solver keeps bodies apart.
pub struct RapierPhysics {
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    arena_m: f64,
    radius_m: f64,
    mass_kg: f64,
    wheelbase_m: f64,
    max_speed: f64,
    substeps: usize,
    params: IntegrationParameters,
}

/// Wall thickness; anything thicker than a tick's travel works.
const WALL_M: f64 = 0.05;

impl RapierPhysics {
    pub fn new(cfg: &SimConfig) -> RapierPhysics {
        let mut params = IntegrationParameters::default();
        params.dt = (cfg.tick_s / cfg.physics.substeps as f64) as Real;
        params.num_solver_iterations = cfg.physics.solver_iterations;
        // rapier scales its tolerances by `length_unit`. Smaller units (0.1,
        // 0.3, one diameter) were measured to give *deeper* robot overlaps in
        // crowds, because the speculative contact margin then falls below the
        // 1 mm a robot travels per 0.1 s step; 1 m, rapier's default, was best.
        params.length_unit = 1.0;
        RapierPhysics {
            world: PhysicsWorld::new(),
            bodies: Vec::new(),
            arena_m: cfg.arena.size_m,
            radius_m: cfg.robots.radius_m,
            mass_kg: cfg.robots.mass_kg,
            wheelbase_m: cfg.robots.wheelbase_m,
            max_speed: cfg.robots.max_speed_m_s,
            substeps: cfg.physics.substeps,
            params,
        }
    }
}

impl Physics for RapierPhysics {
    fn reset(&mut self, poses: &[Pose]) {
        // A fresh world each evaluation: contact caches and warm-start impulses
        // of the previous evaluation must not leak into this one, so that an
        // evaluation depends only on its seed and controllers.
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters = self.params;
        let (h, t) = ((self.arena_m / 2.0) as Real, WALL_M as Real);
        for (x, y, hx, hy) in [(0.0, h + t, h + 2.0 * t, t), (0.0, -h - t, h + 2.0 * t, t), (h + t, 0.0, t, h), (-h - t, 0.0, t, h)] {
            world.insert(
                RigidBodyBuilder::fixed().translation(Vector::new(x, y)),
                ColliderBuilder::cuboid(hx, hy).friction(0.0).restitution(0.0),
            );
        }
        self.bodies.clear();
        for p in poses {
            let (handle, _) = world.insert(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(p.x as Real, p.y as Real))
                    .rotation(p.theta as Real)
                    .can_sleep(false),
                ColliderBuilder::ball(self.radius_m as Real).mass(self.mass_kg as Real).friction(0.0).restitution(0.0),
            );
            self.bodies.push(handle);
        }
        self.world = world;
    }

    fn step(&mut self, commands: &[MotorCommand], poses: &mut [Pose]) {
        for _ in 0..self.substeps {
            for (cmd, &handle) in commands.iter().zip(&self.bodies) {
                let body = &mut self.world.bodies[handle];
                let (v, w) = drive(cmd, self.max_speed, self.wheelbase_m);
                let rot = body.rotation();
                let (c, s) = (rot.cos(), rot.sin());
                body.set_linvel(Vector::new(c * v as Real, s * v as Real), true);
                body.set_angvel(w as Real, true);
            }
            self.world.step();
        }
        for (pose, &handle) in poses.iter_mut().zip(&self.bodies) {
            let body = &self.world.bodies[handle];
            let t = body.translation();
            *pose = Pose { x: t.x as f64, y: t.y as f64, theta: body.rotation().angle() as f64 };
        }
    }
}
