//! An evaluation in lockstep: each tick the readings go out, the node waits
//! for every robot's command for that tick, then steps; a silent robot or
//! a second driver ends the evaluation with an [`Abort`] naming it.

use super::*;

/// Why an evaluation ended early.
#[derive(Debug)]
pub(super) enum Abort {
    /// These robots sent no command for tick `since` within the tick timeout
    /// (or, at the first tick, within the handshake timeout).
    Silent { robots: Vec<usize>, since: u64, waited: Duration },
    /// Two writers drive one robot.
    TwoDrivers { robot: usize, first: Gid, second: Gid },
    /// DDS failed.
    Dds(RosError),
}

impl std::fmt::Display for Abort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Abort::Silent { robots, since, waited } => write!(
                f,
                "controller for robots {} silent since tick {since} (no command within {waited:?})",
                crate::args::robot_ranges(robots)
            ),
            Abort::TwoDrivers { robot, first, second } => write!(
                f,
                "robot {robot} has two command publishers ({first:?} and {second:?}): only one controller may drive a robot; stop the other (or leave the robot out with --external-robots)"
            ),
            Abort::Dds(e) => write!(f, "{e}"),
        }
    }
}

impl From<RosError> for Abort {
    fn from(e: RosError) -> Abort {
        Abort::Dds(e)
    }
}

impl SimNode {
    pub(super) fn run_evaluation(&mut self, req: &wire::EvaluateRequest) -> wire::EvaluateResponse {
        self.evaluation_drops = self.drops.mark();
        let mine = &self.opts.fingerprint;
        if !req.fingerprint.is_empty() && !mine.is_empty() && req.fingerprint != *mine {
            let message = format!(
                "the simulator runs another configuration (fingerprint {mine}) than the caller's ({}): start both with the same experiment, setting and flags",
                req.fingerprint
            );
            return self.answer(false, message);
        }
        if let Err(e) = self.sim.reset(EvaluationSeed { trial_seed: req.trial_seed, index: req.evaluation_index }) {
            return self.answer(false, e.to_string());
        }
        // Commands that came before this evaluation belong to none.
        let _ = self.take_commands(None, &mut |_, _, _| Ok(()));
        self.robots.iter_mut().for_each(|r| r.driver = None);
        self.refresh_listeners(true);
        let ticks = self.sim.config().ticks;
        for local in 0..ticks {
            if let Err(abort) = self.lockstep_tick(local == 0) {
                let mut resp = self.answer(false, abort.to_string());
                if let Abort::Silent { robots, since, .. } = abort {
                    resp.silent_robots = robots.iter().map(|&i| i as u32).collect();
                    resp.silent_since_tick = since;
                }
                return resp;
            }
        }
        let out = self.sim.outcome();
        let m = out.metrics;
        wire::EvaluateResponse {
            fitness: out.fitness,
            mean_light_distance_m: m.mean_light_distance_m,
            phototaxis_fraction: m.phototaxis_fraction,
            clusters: m.clusters as u32,
            largest_cluster_fraction: m.largest_cluster_fraction,
            ..self.answer(true, String::new())
        }
    }

    /// One command for robot `i` in lockstep: counts if it is for this tick
    /// and from the robot's one driver.
    pub(super) fn accept(
        &mut self,
        i: usize,
        (tick, c, writer): (u64, MotorCommand, Gid),
    ) -> std::result::Result<(), Abort> {
        match self.robots[i].driver {
            None => self.robots[i].driver = Some(writer),
            Some(first) if first != writer => return Err(Abort::TwoDrivers { robot: i, first, second: writer }),
            Some(_) => {}
        }
        if tick != self.tick || self.got[i] {
            return Ok(());
        }
        let in_range = |v: f64| (0.0..=1.0).contains(&v);
        if !(in_range(c.left) && in_range(c.right)) {
            // Applied as the embedded run would (clamped, NaN as 0), and counted.
            self.drops.count(Topic::Robot(i, RobotTopic::MotorCmd), "out-of-range command (clamped)");
        }
        self.got[i] = true;
        self.commands[i] = c;
        Ok(())
    }

    /// One tick: publish, wait for every command, step. A robot silent for
    /// the tick timeout (the handshake timeout at the first tick) ends the
    /// evaluation: no tick is ever stepped with a command missing.
    pub(super) fn lockstep_tick(&mut self, first: bool) -> std::result::Result<(), Abort> {
        self.refresh_listeners(false);
        self.heartbeat(first);
        self.publish_state();
        self.publish_readings();
        let n = self.robots.len();
        self.got.iter_mut().for_each(|g| *g = false);
        let start = Instant::now();
        let mut last_send = start;
        // Reused across ticks (an aborted tick leaves it taken: it is rebuilt).
        let mut woken = std::mem::take(&mut self.woken);
        woken.clear();
        woken.resize(n + 1, true);
        let limit = if first { self.opts.handshake_timeout } else { self.opts.tick_timeout };
        loop {
            let mut accept = |s: &mut SimNode, i, c| s.accept(i, c);
            self.take_commands(Some(&woken), &mut accept)?;
            if self.got.iter().all(|&g| g) {
                break;
            }
            let now = Instant::now();
            if now - start > limit {
                let robots: Vec<usize> = (0..n).filter(|&i| !self.got[i]).collect();
                return Err(Abort::Silent { robots, since: self.tick, waited: limit });
            }
            self.heartbeat(false);
            if first && now - last_send > self.opts.handshake_resend {
                self.refresh_listeners(true);
                self.publish_state();
                self.publish_readings();
                last_send = now;
            }
            let wait = Duration::from_millis(if first { 20 } else { 50 });
            let tokens = self.waiter.wait(wait)?;
            woken.iter_mut().for_each(|w| *w = tokens.is_empty());
            for t in tokens {
                if let Some(w) = woken.get_mut(t.0) {
                    *w = true;
                }
            }
        }
        self.woken = woken;
        self.tap_tick();
        let commands = std::mem::take(&mut self.commands);
        self.sim.step(&commands);
        self.commands = commands;
        self.tick += 1;
        Ok(())
    }
}
