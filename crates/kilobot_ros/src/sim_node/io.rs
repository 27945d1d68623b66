//! A tick's topics: who reads what (from discovery), the readings and the
//! world's state published where someone reads them, and the commands
//! taken from the robots' and the swarm's subscriptions.

use super::*;

/// A command as it arrived: the tick it is for, the command, its writer.
pub(super) type Arrived = (u64, MotorCommand, Gid);

impl SimNode {
    /// Finds out from discovery who reads what, at most once a second unless `now`.
    pub(super) fn refresh_listeners(&mut self, now: bool) {
        if !now && self.listeners_at.elapsed() < Duration::from_secs(1) {
            return;
        }
        self.listeners_at = Instant::now();
        let readers = self.context.readers();
        let ns = &self.opts.namespace;
        let wanted = |t: Topic| readers.read(&t.name_in(ns));
        self.listeners = Listeners {
            clock: wanted(Topic::Clock),
            poses: wanted(Topic::Poses),
            markers: wanted(Topic::Markers),
            lights: wanted(Topic::Lights),
            swarm: wanted(Topic::SwarmReadings),
        };
        for (i, r) in self.robots.iter_mut().enumerate() {
            r.wants_light = wanted(Topic::Robot(i, RobotTopic::Light));
            r.wants_neighbours = wanted(Topic::Robot(i, RobotTopic::Neighbours));
        }
    }

    /// Publishes this tick's readings: in one swarm message, and on each
    /// robot's own topics where someone reads them. A reading that cannot
    /// go out (a full reliable window) leaves its robot silent for now: the
    /// handshake re-sends, and a robot silent for a whole tick timeout ends
    /// the evaluation.
    pub(super) fn publish_readings(&mut self) {
        let tick = self.tick;
        let sensors = self.sim.sense();
        if self.listeners.swarm {
            traffic::swarm_readings(tick, sensors, &mut self.readings);
            let _ = self.swarm_readings.publish(self.readings.clone());
        }
        for (r, s) in self.robots.iter().zip(sensors) {
            if r.wants_light {
                let _ = r.light.publish(traffic::light_reading(tick, s));
            }
            if r.wants_neighbours {
                let _ = r.neighbours.publish(traffic::neighbours(tick, s));
            }
        }
    }

    /// Publishes the world's state where someone reads it; a viewer that
    /// cannot keep up loses frames, never the lockstep.
    pub(super) fn publish_state(&mut self) {
        let l = &self.listeners;
        if !(l.clock || l.poses || l.lights || l.markers) {
            return;
        }
        let state = traffic::tick_state(&self.sim, self.tick);
        if l.clock {
            let _ = self.clock.publish(state.clock);
        }
        if l.poses {
            let _ = self.poses.publish(state.poses);
        }
        if l.lights {
            let _ = self.lights.publish(state.lights);
        }
        if let Some(markers) = state.markers.filter(|_| l.markers) {
            let _ = self.markers.publish(markers);
        }
    }

    /// Takes the commands that have arrived (of robot `only`, or all) and
    /// hands each valid one to `accept(robot, command, writer)`.
    pub(super) fn take_commands(
        &mut self,
        woken: Option<&[bool]>,
        accept: &mut dyn FnMut(&mut SimNode, usize, Arrived) -> std::result::Result<(), Abort>,
    ) -> std::result::Result<(), Abort> {
        let n = self.robots.len();
        if woken.is_none_or(|w| w[n]) {
            while let Some((m, info)) = self.drops.take(&self.swarm_commands, Topic::SwarmCommands) {
                match traffic::commands_of(&m, n) {
                    Ok(list) => {
                        for (i, c) in list {
                            accept(self, i, (m.tick, c, info.publisher_gid()))?;
                        }
                    }
                    Err(traffic::SwarmLayoutError::Lengths) => {
                        self.drops.count(Topic::SwarmCommands, "inconsistent arrays")
                    }
                    Err(traffic::SwarmLayoutError::UnknownRobot(_)) => {
                        self.drops.count(Topic::SwarmCommands, "a robot that does not exist")
                    }
                    Err(traffic::SwarmLayoutError::Repeated(_)) => {
                        self.drops.count(Topic::SwarmCommands, "a robot twice")
                    }
                }
            }
        }
        for i in 0..n {
            if woken.is_some_and(|w| !w[i]) {
                continue;
            }
            let topic = Topic::Robot(i, RobotTopic::MotorCmd);
            while let Some((m, info)) = self.drops.take(&self.robots[i].motor_cmd, topic) {
                accept(self, i, (m.tick, MotorCommand { left: m.left, right: m.right }, info.publisher_gid()))?;
            }
        }
        Ok(())
    }
}
