//! `kilobots replay BAG --render OUT.gif`: the arena, robots, headings and
//! lights drawn from the poses and lights a bag recorded.

use crate::bag::{decode, read_mcap};
use crate::experiment::ExperimentConfig;
use crate::snapshot::Frame;
use kilobot_msgs as wire;
use kilobot_sim_node::{Light, Pose, cluster_labels};
use std::path::Path;

/// Yaw of a quaternion that only rotates about z.
fn yaw(q: &wire::Quaternion) -> f64 {
    2.0 * q.z.atan2(q.w)
}

/// Frames of every `every`-th recorded pose message, with the lights last
/// seen at or before it, and the config stored in the bag.
pub fn frames(bag: &Path, every: usize) -> Result<(ExperimentConfig, Vec<Frame>), String> {
    let bytes = read_mcap(bag)?;
    let info = crate::bag::inspect(bag)?;
    let yaml = info.config.ok_or("the bag stores no config, so the arena size is unknown")?;
    let cfg = ExperimentConfig::from_yaml(&yaml, "the bag's config").map_err(|e| e.to_string())?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| format!("not a readable MCAP file: {e}"))?;
    // Lights by log time, so that a frame gets the lights of its own tick
    // whatever order the two topics were written in.
    let mut lights: std::collections::BTreeMap<u64, Vec<Light>> = Default::default();
    let (mut frames, mut times, mut n) = (Vec::new(), Vec::new(), 0usize);
    for m in stream {
        let m = m.map_err(|e| format!("reading the bag: {e}"))?;
        match m.channel.topic.as_str() {
            "/kilobots/lights" => {
                let l: wire::Lights = decode(&m.data)?;
                lights.insert(
                    m.log_time,
                    l.positions.iter().zip(&l.on).map(|(p, &on)| Light { x: p.x, y: p.y, on }).collect(),
                );
            }
            "/kilobots/poses" => {
                if n % every == 0 {
                    let p: wire::PoseArray = decode(&m.data)?;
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
        return Err("the bag holds no /kilobots/poses: record with --record final".into());
    }
    Ok((cfg, frames))
}

/// Renders the bag's poses into an animated GIF.
pub fn render(bag: &Path, out: &Path, every: usize) -> Result<usize, String> {
    let (cfg, frames) = frames(bag, every.max(1))?;
    crate::plot::render_gif(out, &frames, cfg.sim.arena.size_m, cfg.sim.robots.radius_m, 60)?;
    Ok(frames.len())
}
