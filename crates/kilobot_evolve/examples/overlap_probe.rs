//! How deep do robots overlap in a crowd? 3000 ticks of exp1a with every
//! robot driving at nearly full speed (rows (1.0, 0.97)), reporting the worst
//! robot-robot overlap and wall penetration seen, on rapier2d (its solver
//! iterations) or, when asked, on the kinematic backend (its push-apart passes).
//!
//!     cargo run --release --example overlap_probe -- ROBOTS SOLVER_ITERATIONS [rapier2d|kinematic]
use kilobot_controller::{Lut, LutController};
use kilobot_evolve::{ExperimentConfig, Setting};
use kilobot_sim::EvaluationSeed;
fn main() {
    let mut cfg = ExperimentConfig::load("exp1a").unwrap();
    let n: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(200);
    let iters: usize = std::env::args().nth(2).map(|a| a.parse().unwrap()).unwrap_or(1);
    cfg.sim.robots.count = n;
    cfg.sim.physics.solver_iterations = iters;
    cfg.sim.physics.backend =
        std::env::args().nth(3).map_or(kilobot_sim::PhysicsBackend::Rapier2d, |b| b.parse().unwrap());
    let setting: Setting = "N".parse().unwrap();
    let index = cfg.index(&setting);
    let mut sim = cfg.simulation(&setting).unwrap();
    let genes: Vec<f64> = (0..20).map(|i| if i % 2 == 0 { 1.0 } else { 0.97 }).collect();
    let mut c: Vec<LutController> =
        (0..n).map(|_| LutController::new(Lut::from_genes(&genes).unwrap(), index)).collect();
    sim.reset(EvaluationSeed { trial_seed: 1, index: 0 }).unwrap();
    let r = cfg.sim.robots.radius_m;
    let (mut worst_pair, mut worst_wall) = (0.0f64, 0.0f64);
    let mut cmds = vec![Default::default(); n];
    for _ in 0..3000 {
        let s = sim.sense().to_vec();
        for i in 0..n {
            cmds[i] = kilobot_controller::Controller::step(&mut c[i], &s[i]);
        }
        sim.step(&cmds);
        let p = sim.poses();
        for i in 0..n {
            worst_wall = worst_wall.max(p[i].x.abs().max(p[i].y.abs()) + r - 0.5);
            for j in i + 1..n {
                let d = (p[i].x - p[j].x).hypot(p[i].y - p[j].y);
                worst_pair = worst_pair.max(2.0 * r - d);
            }
        }
    }
    println!(
        "n={n} iters={iters} {}: worst pair overlap {:.3} mm, worst wall penetration {:.3} mm",
        cfg.sim.physics.backend,
        worst_pair * 1e3,
        worst_wall * 1e3
    );
}
