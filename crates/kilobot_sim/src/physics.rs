//! Physics backends: differential drive, walls and robot-robot contacts.
//!
//! The simulator talks to a backend only through [`Physics`], so everything
//! above it (sensors, noise, radio, controllers, fitness) is shared by every
//! backend.

use crate::config::{Motion, PhysicsBackend, SimConfig};
use crate::isa;
use crate::kernels::{cos_sin_series, separation};
use crate::neighbours::NeighbourList;
use kilobot_controller::{KILOBOT_MOTOR_ON, MotorCommand};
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
        PhysicsBackend::Kinematic => Box::new(KinematicPhysics::new(cfg)),
    }
}

/// Body velocity from a motor command: v along the heading, w
/// counter-clockwise, by the config's motion model (MODEL.md §2, §10).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Drive {
    motion: Motion,
    max_speed: f64,
    /// 1 / wheelbase: a multiplication per robot instead of a division.
    inv_wheelbase: f64,
    /// Kilobot motion: the forward speed, the turn rate (rad/s), and the
    /// speed of the centre while turning about a leg (rate x wheelbase / 2).
    forward: f64,
    turn: f64,
    turn_speed: f64,
}

impl Drive {
    pub(crate) fn new(cfg: &SimConfig) -> Drive {
        let r = &cfg.robots;
        let turn = r.kilobot_turn_deg_s.to_radians();
        Drive {
            motion: r.motion,
            max_speed: r.max_speed_m_s,
            inv_wheelbase: 1.0 / r.wheelbase_m,
            forward: r.kilobot_forward_m_s,
            turn,
            turn_speed: turn * 0.5 * r.wheelbase_m,
        }
    }

    /// (v, w) of a robot given `cmd`.
    #[inline(always)]
    pub(crate) fn velocities(&self, cmd: &MotorCommand) -> (f64, f64) {
        match self.motion {
            Motion::Differential => {
                let (vl, vr) = (cmd.left * self.max_speed, cmd.right * self.max_speed);
                (0.5 * (vl + vr), (vr - vl) * self.inv_wheelbase)
            }
            Motion::Kilobot => {
                // Each motor on or off (a NaN is off); branch-free, so that
                // the loop over robots still vectorises.
                let l = if cmd.left >= KILOBOT_MOTOR_ON { 1.0 } else { 0.0 };
                let r = if cmd.right >= KILOBOT_MOTOR_ON { 1.0 } else { 0.0 };
                let both = l * r;
                let one = l + r - 2.0 * both;
                (self.forward * both + self.turn_speed * one, self.turn * (r - l))
            }
        }
    }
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
    drive: Drive,
    substeps: usize,
    params: IntegrationParameters,
}

/// Wall thickness; anything thicker than a tick's travel works.
const WALL_M: f64 = 0.05;

impl RapierPhysics {
    pub fn new(cfg: &SimConfig) -> RapierPhysics {
        let params = IntegrationParameters {
            dt: (cfg.tick_s / cfg.physics.substeps as f64) as Real,
            num_solver_iterations: cfg.physics.solver_iterations,
            // rapier scales its tolerances by `length_unit`. Smaller units (0.1,
            // 0.3, one diameter) were measured to give *deeper* robot overlaps in
            // crowds, because the speculative contact margin then falls below the
            // 1 mm a robot travels per 0.1 s step; 1 m, rapier's default, was best.
            length_unit: 1.0,
            ..IntegrationParameters::default()
        };
        RapierPhysics {
            world: PhysicsWorld::new(),
            bodies: Vec::new(),
            arena_m: cfg.arena.size_m,
            radius_m: cfg.robots.radius_m,
            mass_kg: cfg.robots.mass_kg,
            drive: Drive::new(cfg),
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
        for (x, y, hx, hy) in
            [(0.0, h + t, h + 2.0 * t, t), (0.0, -h - t, h + 2.0 * t, t), (h + t, 0.0, t, h), (-h - t, 0.0, t, h)]
        {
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
                let (v, w) = self.drive.velocities(cmd);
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

/// A kinematic backend in the manner of Kilombo and ARGoS's point-mass
/// engine: the differential drive moves each robot exactly, then a few
/// Gauss-Seidel passes push overlapping pairs apart along their centre line
/// (each by half the overlap) and clamp robots inside the walls.
///
/// Deterministic, and independent of how pairs are found: a pass visits the
/// pairs (i, j), i < j, in ascending order of i, then j, exactly as an
/// all-pairs loop would. The candidates come from a Verlet list
/// (`NeighbourList`) that a grid rebuilds only after some robot has moved
/// a robot radius, so the cost is linear in the number of robots.
pub struct KinematicPhysics {
    poses: Vec<Pose>,
    /// cos and sin of each heading, kept beside theta so that a step needs no
    /// trigonometric call (they were 13% of a tick); in arrays of their own
    /// so that the drive loop vectorises.
    cos: Vec<f64>,
    sin: Vec<f64>,
    contacts: NeighbourList,
    half: f64,
    radius: f64,
    drive: Drive,
    dt: f64,
    substeps: usize,
    passes: usize,
}

/// The contact candidates: pairs within a diameter plus a skin of another
/// diameter (rebuilt after a robot moves a radius, some sixteen ticks at
/// full speed; a skin of one radius or of two diameters was 1.5% slower).
fn contact_list(cfg: &SimConfig) -> NeighbourList {
    let r = cfg.robots.radius_m;
    NeighbourList::new(cfg.arena.size_m, 2.0 * r, 2.0 * r, r, cfg.robots.count)
}

impl KinematicPhysics {
    pub fn new(cfg: &SimConfig) -> KinematicPhysics {
        let r = cfg.robots.radius_m;
        KinematicPhysics {
            poses: Vec::new(),
            cos: Vec::new(),
            sin: Vec::new(),
            contacts: contact_list(cfg),
            half: cfg.arena.size_m / 2.0,
            radius: r,
            drive: Drive::new(cfg),
            dt: cfg.tick_s / cfg.physics.substeps as f64,
            substeps: cfg.physics.substeps,
            passes: cfg.physics.solver_iterations,
        }
    }

    /// One push-apart pass; returns whether any pair overlapped. (Inlined
    /// into the step, so that the step's x86-64-v3 copy has it too.)
    #[inline(always)]
    fn separate(&mut self) -> bool {
        let KinematicPhysics { poses, contacts, radius, half, .. } = self;
        let any = push_apart(poses, 2.0 * *radius, contacts);
        let lim = *half - *radius;
        for p in poses.iter_mut() {
            p.x = p.x.clamp(-lim, lim);
            p.y = p.y.clamp(-lim, lim);
        }
        any
    }
}

/// Pushes every pair (i, j), i < j, closer than `min` apart, visiting i
/// ascending and, for each i, j ascending; returns whether any pair
/// overlapped. The candidates come from `list`, which is kept valid
/// throughout: a push that carries a robot beyond the list's slack rebuilds
/// it on the spot and the pass goes on after j, so the pass equals an
/// all-pairs loop however far the pushes carry the robots.
#[inline(always)]
fn push_apart(poses: &mut [Pose], min: f64, list: &mut NeighbourList) -> bool {
    let min2 = min * min;
    let mut any = false;
    list.update(poses);
    // The list's pairs as a slice held through the pass (not reloaded
    // after every push), taken afresh after a rebuild.
    let mut view = list.view();
    let mut k = 0;
    while k < view.pairs.len() {
        let (i, j) = view.pairs[k];
        let (i, j) = (i as usize, j as usize);
        k += 1;
        let (dx, dy) = (poses[j].x - poses[i].x, poses[j].y - poses[i].y);
        let d2 = dx * dx + dy * dy;
        if d2 >= min2 {
            continue;
        }
        any = true;
        let (px, py) = separation(dx, dy, d2, min);
        poses[i].x -= px;
        poses[i].y -= py;
        poses[j].x += px;
        poses[j].y += py;
        if view.moved_too_far(i, &poses[i]) || view.moved_too_far(j, &poses[j]) {
            list.rebuild(poses);
            view = list.view();
            // Go on after (i, j) in the new list's order.
            k = view.pairs.partition_point(|&p| p <= (i as u32, j as u32));
        }
    }
    any
}

impl Physics for KinematicPhysics {
    fn reset(&mut self, poses: &[Pose]) {
        self.poses.clear();
        self.poses.extend_from_slice(poses);
        self.cos.clear();
        self.cos.extend(poses.iter().map(|p| p.theta.cos()));
        self.sin.clear();
        self.sin.extend(poses.iter().map(|p| p.theta.sin()));
        self.contacts.invalidate();
    }

    fn step(&mut self, commands: &[MotorCommand], poses: &mut [Pose]) {
        isa::fastest!(step_v3(self, commands, poses) else self.step_now(commands, poses))
    }
}

isa::v3_copy!(
    fn step_v3(physics: &mut KinematicPhysics, commands: &[MotorCommand], poses: &mut [Pose]) = KinematicPhysics::step_now
);

impl KinematicPhysics {
    /// [`Physics::step`]'s work, for both of its copies ([`crate::isa`]).
    #[inline(always)]
    fn step_now(&mut self, commands: &[MotorCommand], poses: &mut [Pose]) {
        // The series serves every robot unless some command turns one more
        // than 0.1 rad in half a step (never at the Kilobot's speeds): then
        // the drive with its libm fallback for large turns runs instead.
        // (A branch-free "and" over all robots, which vectorises.)
        let small =
            commands.iter().fold(true, |all, cmd| all & ((0.5 * self.drive.velocities(cmd).1 * self.dt).abs() <= 0.1));
        for _ in 0..self.substeps {
            let KinematicPhysics { poses, cos, sin, drive, dt, .. } = self;
            if small {
                // Branch-free over all robots (the turn's wrap included), so
                // that the compiler vectorises it.
                drive_all(poses, cos, sin, commands, drive, *dt, cos_sin_series);
            } else {
                drive_all(poses, cos, sin, commands, drive, *dt, small_angle_cos_sin);
            }
            for _ in 0..self.passes {
                // A pass that found no overlap leaves nothing for the next one.
                if !self.separate() {
                    break;
                }
            }
        }
        poses.copy_from_slice(&self.poses);
    }
}

/// One drive step of `dt` for every robot, with `cos_sin` for the cos and
/// sin of half its turn. Midpoint rule: translate along the heading turned
/// by half this step's rotation, then turn the rest of the way.
#[inline(always)]
fn drive_all(
    poses: &mut [Pose],
    cos: &mut [f64],
    sin: &mut [f64],
    commands: &[MotorCommand],
    drive: &Drive,
    dt: f64,
    cos_sin: impl Fn(f64) -> (f64, f64),
) {
    for (((c0, s0), p), cmd) in cos.iter_mut().zip(sin.iter_mut()).zip(poses.iter_mut()).zip(commands) {
        let (v, w) = drive.velocities(cmd);
        let (c, s) = cos_sin(0.5 * w * dt);
        let mid = (*c0 * c - *s0 * s, *c0 * s + *s0 * c);
        let turned = (mid.0 * c - mid.1 * s, mid.0 * s + mid.1 * c);
        // Renormalise (one Newton step towards length 1) so rounding cannot drift.
        let k = 1.5 - 0.5 * (turned.0 * turned.0 + turned.1 * turned.1);
        (*c0, *s0) = (turned.0 * k, turned.1 * k);
        p.x += v * mid.0 * dt;
        p.y += v * mid.1 * dt;
        p.theta = wrap_angle(p.theta + w * dt);
    }
}

/// cos and sin of an angle, by Taylor series for the small angles one step
/// turns (|a| <= 0.1 rad: error below 1e-14), by libm otherwise.
fn small_angle_cos_sin(a: f64) -> (f64, f64) {
    if a.abs() > 0.1 { cos_sin_libm(a) } else { cos_sin_series(a) }
}

/// An angle brought back into (-pi, pi] after one step's turn.
#[inline(always)]
fn wrap_angle(theta: f64) -> f64 {
    use std::f64::consts::PI;
    // Two selects instead of an if-else chain, so that a loop over robots
    // needs no branch. The same angle: for a theta above pi, `theta - 2 pi`
    // is exact up to 4 pi (Sterbenz) and larger beyond, so it stays above
    // -pi and the second select never undoes the first.
    let theta = if theta > PI { theta - 2.0 * PI } else { theta };
    if theta <= -PI { theta + 2.0 * PI } else { theta }
}

/// The rare large turn. Out of line on purpose: LLVM treats `cos` and `sin`
/// as side-effect free and, inlined, computed them for every robot and
/// threw the result away (a measured 12% of a run).
#[cold]
#[inline(never)]
fn cos_sin_libm(a: f64) -> (f64, f64) {
    (a.cos(), a.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Verlet list changes speed, never results: a crowd pushed around
    /// for many ticks ends bit for bit where an all-pairs loop puts it.
    #[test]
    fn kinematic_contacts_equal_an_all_pairs_loop() {
        use rand::{Rng, SeedableRng};
        let cfg = SimConfig::paper_for_tests(120);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        // A dense blob in one corner, so that contacts are many.
        let start: Vec<Pose> = (0..cfg.robots.count)
            .map(|_| Pose {
                x: rng.random_range(-0.45..-0.1),
                y: rng.random_range(-0.45..-0.1),
                theta: rng.random_range(-3.0..3.0),
            })
            .collect();
        let commands: Vec<MotorCommand> =
            (0..cfg.robots.count).map(|_| MotorCommand { left: rng.random(), right: rng.random() }).collect();
        let mut fast = KinematicPhysics::new(&cfg);
        let mut all_pairs = KinematicPhysics::new(&cfg);
        // A skin wider than the arena: every pair listed, never rebuilt.
        all_pairs.contacts =
            NeighbourList::new(1.0, 2.0 * cfg.robots.radius_m, 10.0, cfg.robots.radius_m, cfg.robots.count);
        fast.reset(&start);
        all_pairs.reset(&start);
        let (mut a, mut b) = (start.clone(), start.clone());
        for _ in 0..3000 {
            fast.step(&commands, &mut a);
            all_pairs.step(&commands, &mut b);
            assert_eq!(a, b);
        }
        let builds = fast.contacts.builds;
        assert!(
            builds > 5 && builds < 1000,
            "the test must cross list rebuilds, and not rebuild every tick ({builds})"
        );
        assert_eq!(all_pairs.contacts.builds, 1);
    }

    /// One robot turning hard sends the whole swarm through the
    /// robot-by-robot loop; every other robot moves exactly as it does in
    /// the branch-free loop that serves swarms of small turns.
    #[test]
    fn the_large_turn_fallback_moves_small_turners_as_the_fast_loop_does() {
        let mut cfg = SimConfig::paper_for_tests(4);
        cfg.robots.max_speed_m_s = 0.2; // a full-speed spin turns 0.4 rad in half a step
        // Far apart: no contacts.
        let start: Vec<Pose> =
            (0..4).map(|i| Pose { x: -0.3 + 0.2 * i as f64, y: 0.1, theta: 0.3 * i as f64 }).collect();
        let gentle = MotorCommand { left: 0.02, right: 0.03 };
        let spin = MotorCommand { left: 0.0, right: 1.0 };
        let (mut fast, mut fallback) = (KinematicPhysics::new(&cfg), KinematicPhysics::new(&cfg));
        fast.reset(&start);
        fallback.reset(&start);
        let (mut a, mut b) = (start.clone(), start.clone());
        for _ in 0..500 {
            fast.step(&[gentle, gentle, gentle, gentle], &mut a);
            fallback.step(&[gentle, gentle, gentle, spin], &mut b);
        }
        assert_eq!(a[..3], b[..3]);
        assert_ne!(a[3], b[3]);
        assert!(b[3].theta.abs() <= std::f64::consts::PI);
    }

    /// Kilobot motion (MODEL.md §10) on both backends: both motors on
    /// drive straight at the forward speed, one motor turns the robot at
    /// the turn rate about the other leg, which stays put, and values below
    /// 0.5 (or NaN) stand still.
    #[test]
    fn kilobot_motion_goes_forward_turns_about_a_leg_or_stands() {
        let mut cfg = SimConfig::paper_for_tests(4);
        cfg.robots.motion = Motion::Kilobot;
        let half_wheelbase = 0.5 * cfg.robots.wheelbase_m;
        // Far apart (no contacts), all facing +x.
        let start: Vec<Pose> = (0..4).map(|i| Pose { x: -0.3 + 0.2 * i as f64, y: 0.0, theta: 0.0 }).collect();
        let commands = [
            MotorCommand { left: 0.5, right: 0.9 },      // forward
            MotorCommand { left: 1.0, right: 0.2 },      // clockwise about the right leg
            MotorCommand { left: 0.49, right: 0.6 },     // counter-clockwise about the left leg
            MotorCommand { left: f64::NAN, right: 0.3 }, // stands
        ];
        for backend in PhysicsBackend::ALL {
            cfg.physics.backend = backend;
            let mut physics = super::backend(&cfg);
            physics.reset(&start);
            let mut poses = start.clone();
            // Two seconds: 2 cm forward, 90 degrees of turn.
            for _ in 0..20 {
                physics.step(&commands, &mut poses);
            }
            // The kinematic midpoint step follows the arc to micrometres; rapier2d integrates in f32.
            let tol = if backend == PhysicsBackend::Kinematic { 1e-5 } else { 2e-3 };
            let close = |a: f64, b: f64| (a - b).abs() < tol;
            let [fwd, cw, ccw, still] = [poses[0], poses[1], poses[2], poses[3]];
            assert!(
                close(fwd.x - start[0].x, 0.02) && close(fwd.y, 0.0) && close(fwd.theta, 0.0),
                "{backend}: {fwd:?}"
            );
            let quarter = std::f64::consts::FRAC_PI_2;
            assert!(close(cw.theta, -quarter) && close(ccw.theta, quarter), "{backend}: {cw:?} {ccw:?}");
            // The pivot leg, a half wheelbase to the side, stays where it was.
            let leg = |p: Pose, side: f64| {
                (p.x - side * half_wheelbase * p.theta.sin(), p.y + side * half_wheelbase * p.theta.cos())
            };
            let (x, y) = leg(cw, -1.0);
            assert!(close(x, start[1].x) && close(y, -half_wheelbase), "{backend}: right leg moved to ({x}, {y})");
            let (x, y) = leg(ccw, 1.0);
            assert!(close(x, start[2].x) && close(y, half_wheelbase), "{backend}: left leg moved to ({x}, {y})");
            assert!(close(still.x, start[3].x) && close(still.y, 0.0) && still.theta == 0.0, "{backend}: {still:?}");
        }
    }

    #[test]
    fn small_angle_series_matches_libm() {
        for i in -200..=200 {
            let a = i as f64 * 0.0007;
            let (c, s) = small_angle_cos_sin(a);
            assert!((c - a.cos()).abs() < 1e-14 && (s - a.sin()).abs() < 1e-14, "{a}");
        }
    }
}
