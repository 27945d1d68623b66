//! `kilobots replay BAG --render OUT.gif`: the arena, robots, headings and
//! lights drawn from the poses and lights a bag recorded.

use crate::plot::PlotError;
use crate::snapshot::Frame;
use kilobot_bag::{BagError, BagReader};
use kilobot_evolve::{ExperimentConfig, LoadError};
use kilobot_msgs as wire;
use kilobot_msgs::cdr::decode;
use kilobot_sim::{Light, Pose, cluster_labels};
use std::path::Path;

/// Why a bag could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("the bag stores no config, so the arena size is unknown")]
    NoConfig,
    #[error("the bag's config: {0}")]
    Config(#[from] LoadError),
    #[error("the bag holds no {}: record with --record final", wire::topics::POSES)]
    NoPoses,
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Yaw of a quaternion that only rotates about z.
fn yaw(q: &wire::Quaternion) -> f64 {
    2.0 * q.z.atan2(q.w)
}

/// Frames of every `every`-th recorded pose message, with the lights last
/// seen at or before it, and the config stored in the bag.
pub fn frames(bag: &Path, every: usize) -> Result<(ExperimentConfig, Vec<Frame>), ReplayError> {
    let info = kilobot_bag::inspect(bag)?;
    let yaml = info.config.ok_or(ReplayError::NoConfig)?;
    let cfg = ExperimentConfig::from_yaml(&yaml, "the bag's config")?;
    let reader = BagReader::open(bag)?;
    // Lights by log time, so that a frame gets the lights of its own tick
    // whatever order the two topics were written in.
    let mut lights: std::collections::BTreeMap<u64, Vec<Light>> = Default::default();
    let (mut frames, mut times, mut n) = (Vec::new(), Vec::new(), 0usize);
    for m in reader.messages()? {
        let m = m?;
        match m.topic.as_str() {
            wire::topics::LIGHTS => {
                let l: wire::Lights = decode(&m.data).map_err(BagError::from)?;
                lights.insert(
                    m.log_time,
                    l.positions.iter().zip(&l.on).map(|(p, &on)| Light { x: p.x, y: p.y, on }).collect(),
                );
            }
            wire::topics::POSES => {
                if n % every == 0 {
                    let p: wire::PoseArray = decode(&m.data).map_err(BagError::from)?;
                    let poses: Vec<Pose> = p
                        .poses
                        .iter()
                        .map(|q| Pose { x: q.position.x, y: q.position.y, theta: yaw(&q.orientation) })
                        .collect();
                    let tick = (m.log_time as f64 / 1e9 / cfg.sim.tick_s).round() as u64;
                    let clusters = cluster_labels(&poses, cfg.metrics.cluster_link_m, cfg.sim.arena.size_m);
                    frames.push(Frame { tick, poses, lights: Vec::new(), clusters });
                    times.push(m.log_time);
                }
                n += 1;
            }
            _ => {}
        }
    }
    for (f, t) in frames.iter_mut().zip(times) {
        f.lights = lights.range(..=t).next_back().map(|(_, l)| l.clone()).unwrap_or_default();
    }
    if frames.is_empty() {
        return Err(ReplayError::NoPoses);
    }
    Ok((cfg, frames))
}

/// Renders the bag's poses into an animated GIF.
pub fn render(bag: &Path, out: &Path, every: usize) -> Result<usize, ReplayError> {
    let (cfg, frames) = frames(bag, every.max(1))?;
    crate::plot::render_gif(out, &frames, cfg.sim.arena.size_m, cfg.sim.robots.radius_m, 60)?;
    Ok(frames.len())
}
