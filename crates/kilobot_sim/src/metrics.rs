//! Behavioural metrics at the end of an evaluation (MODEL.md §8): where the robots
//! ended up, since group performance alone misleads.

use crate::config::{ConfigError, check};
use crate::grid::Grid;
use crate::light::{Light, nearest_light_distance};
use crate::physics::Pose;
use kilobot_controller::Task;
use serde::{Deserialize, Serialize};

/// Thresholds of the behavioural metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsConfig {
    /// Positive phototaxis: a robot counts when it is within this distance of the nearest light that is on (0.2 m).
    pub near_light_m: f64,
    /// Negative phototaxis: a robot counts when it is farther than this from the nearest light that is on (0.4 m).
    pub far_light_m: f64,
    /// Two robots are in the same cluster when their centres are within this distance, transitively (0.1 m).
    pub cluster_link_m: f64,
}

impl MetricsConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (v, f) in [
            (self.near_light_m, "near_light_m"),
            (self.far_light_m, "far_light_m"),
            (self.cluster_link_m, "cluster_link_m"),
        ] {
            check(v.is_finite() && v > 0.0, f, || format!("must be a positive number of metres, got {v}"))?;
        }
        Ok(())
    }
}

/// Where the swarm is at the end of an evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationMetrics {
    /// Mean planar distance of the robots to the nearest light that is on, in m.
    pub mean_light_distance_m: f64,
    /// Share of robots within `near_light_m` of that light (positive task) or
    /// farther than `far_light_m` from it (negative task).
    pub phototaxis_fraction: f64,
    /// Number of clusters (connected components of "centres within `cluster_link_m`").
    pub clusters: usize,
    /// Share of the robots in the largest cluster.
    pub largest_cluster_fraction: f64,
}

impl EvaluationMetrics {
    pub fn compute(poses: &[Pose], lights: &[Light], task: Task, cfg: &MetricsConfig, arena_m: f64) -> Self {
        let n = poses.len().max(1) as f64;
        let dists = poses.iter().map(|p| nearest_light_distance(p.x, p.y, lights));
        let (mut sum, mut hits) = (0.0, 0usize);
        for d in dists {
            sum += d;
            hits += usize::from(match task {
                Task::Positive => d <= cfg.near_light_m,
                Task::Negative => d > cfg.far_light_m,
            });
        }
        let sizes = cluster_sizes(poses, cfg.cluster_link_m, arena_m);
        EvaluationMetrics {
            mean_light_distance_m: sum / n,
            phototaxis_fraction: hits as f64 / n,
            clusters: sizes.len(),
            largest_cluster_fraction: sizes.iter().copied().max().unwrap_or(0) as f64 / n,
        }
    }
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The cluster of each robot: connected components of the graph "centres
/// within `link_m`", numbered 0, 1, ... from the largest cluster down (ties:
/// the cluster holding the lowest robot index first).
pub fn cluster_labels(poses: &[Pose], link_m: f64, arena_m: f64) -> Vec<usize> {
    let mut grid = Grid::new(arena_m, link_m);
    grid.rebuild(poses.iter().map(|p| (p.x, p.y)));
    let mut parent: Vec<usize> = (0..poses.len()).collect();
    for (i, p) in poses.iter().enumerate() {
        grid.for_each_near(p.x, p.y, |j| {
            if j > i && (poses[j].x - p.x).hypot(poses[j].y - p.y) <= link_m {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        });
    }
    let roots: Vec<usize> = (0..poses.len()).map(|i| find(&mut parent, i)).collect();
    let mut counts = vec![0usize; poses.len()];
    for &r in &roots {
        counts[r] += 1;
    }
    // Roots are the lowest index of their cluster; order by size, then root.
    let mut order: Vec<usize> = (0..poses.len()).filter(|&r| counts[r] > 0).collect();
    order.sort_by(|&a, &b| counts[b].cmp(&counts[a]).then(a.cmp(&b)));
    let mut label = vec![0usize; poses.len()];
    for (l, &r) in order.iter().enumerate() {
        label[r] = l;
    }
    roots.iter().map(|&r| label[r]).collect()
}

/// Sizes of the connected components of the graph "centres within `link_m`",
/// largest first.
pub fn cluster_sizes(poses: &[Pose], link_m: f64, arena_m: f64) -> Vec<usize> {
    let labels = cluster_labels(poses, link_m, arena_m);
    let mut sizes = vec![0usize; labels.iter().map(|&l| l + 1).max().unwrap_or(0)];
    for l in labels {
        sizes[l] += 1;
    }
    sizes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> Pose {
        Pose { x, y, theta: 0.0 }
    }

    #[test]
    fn chains_link_transitively_and_gaps_split() {
        // 0-1-2 chained at 0.09 m, 3 alone 0.3 m away, 4-5 a pair.
        let poses = [at(0.0, 0.0), at(0.09, 0.0), at(0.18, 0.0), at(0.48, 0.0), at(-0.3, 0.3), at(-0.3, 0.38)];
        assert_eq!(cluster_sizes(&poses, 0.1, 1.0), vec![3, 2, 1]);
        assert_eq!(cluster_labels(&poses, 0.1, 1.0), vec![0, 0, 0, 2, 1, 1]);
    }

    #[test]
    fn metrics_by_hand() {
        let lights = [Light { x: 0.0, y: 0.0, on: true }, Light { x: 0.4, y: 0.4, on: false }];
        let poses = [at(0.1, 0.0), at(0.0, 0.3), at(0.35, 0.4), at(-0.45, 0.0)];
        let cfg = MetricsConfig { near_light_m: 0.2, far_light_m: 0.4, cluster_link_m: 0.1 };
        let m = EvaluationMetrics::compute(&poses, &lights, Task::Positive, &cfg, 1.0);
        // distances to the only light that is on: 0.1, 0.3, 0.5315, 0.45
        let expected = (0.1 + 0.3 + 0.35f64.hypot(0.4) + 0.45) / 4.0;
        assert!((m.mean_light_distance_m - expected).abs() < 1e-12);
        assert_eq!(m.phototaxis_fraction, 0.25);
        assert_eq!(m.clusters, 4);
        assert_eq!(m.largest_cluster_fraction, 0.25);
        let neg = EvaluationMetrics::compute(&poses, &lights, Task::Negative, &cfg, 1.0);
        assert_eq!(neg.phototaxis_fraction, 0.5);
    }
}
