//! The swarm at one tick, as the arena snapshots (paper figures 5, 8, 11,
//! 14) draw it.

use crate::light::Light;
use crate::metrics::cluster_labels;
use crate::physics::Pose;
use crate::sim::Simulation;

/// The swarm at one tick: poses, lights and who clusters with whom.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub tick: u64,
    pub poses: Vec<Pose>,
    pub lights: Vec<Light>,
    /// Cluster of each robot, 0 the largest.
    pub clusters: Vec<usize>,
}

impl Frame {
    /// The swarm as `sim` holds it now, clusters linked within `link_m`.
    pub fn of(sim: &Simulation, link_m: f64) -> Frame {
        Frame {
            tick: sim.tick(),
            poses: sim.poses().to_vec(),
            lights: sim.lights().to_vec(),
            clusters: cluster_labels(sim.poses(), link_m, sim.config().arena.size_m),
        }
    }
}
