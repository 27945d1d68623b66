//! The free-running mode (`kilobot_sim_node --realtime`): wall-clock
//! ticks, each robot driving with the last command it sent, one evaluation
//! after another, reset requests served in between.

use super::*;

impl SimNode {
    /// Free-running demo mode: one tick per `tick_s` of wall-clock time,
    /// each robot driving with the last command it sent (whatever its tick),
    /// a new evaluation (next index) after the last tick; reset requests
    /// are served in between. Runs until `stop` is set.
    pub fn run_realtime(&mut self, trial_seed: u64, stop: &Arc<AtomicBool>) -> Result<()> {
        let period = Duration::from_secs_f64(self.sim.config().tick_s);
        let mut index = 0;
        self.sim.reset(EvaluationSeed { trial_seed, index }).map_err(ctx("placing the robots"))?;
        let mut next = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            if self.sim.tick() >= self.sim.config().ticks {
                index += 1;
                self.sim.reset(EvaluationSeed { trial_seed, index }).map_err(ctx("placing the robots"))?;
            }
            if let Some((id, req)) = self.take_request_reset() {
                self.serve_reset(id, &req);
            }
            self.refresh_listeners(true);
            self.publish_state();
            self.publish_readings();
            next += period;
            loop {
                // In free-running mode a command of any tick counts, and any writer may drive.
                let _ = self.take_commands(None, &mut |s, i, (_, c, _)| {
                    s.commands[i] = c;
                    Ok(())
                });
                let now = Instant::now();
                if now >= next {
                    break;
                }
                self.waiter.wait(next - now)?;
            }
            self.tap_tick();
            let commands = std::mem::take(&mut self.commands);
            self.sim.step(&commands);
            self.commands = commands;
            self.tick += 1;
            self.drops.warn_now_and_then(&self.tools);
        }
        Ok(())
    }
}
