//! What the simulator node says about itself: diagnostics and the
//! heartbeat, what DDS Security refused, its announcement as a worker,
//! and evaluate answers carrying the drop counts.

use super::*;

impl SimNode {
    /// The drop counts so far, with what DDS Security refused.
    pub(super) fn diagnostics(&self) -> wire::Diagnostics {
        let mut counts = self.drops.counts();
        counts.extend(security_rows(rustdds::security_rejections()));
        wire::Diagnostics {
            tick: self.tick,
            dropped_topics: counts.iter().map(|c| c.0.clone()).collect(),
            dropped_reasons: counts.iter().map(|c| c.1.clone()).collect(),
            dropped_counts: counts.iter().map(|c| c.2).collect(),
        }
    }

    /// The diagnostics on the heartbeat topic, if a second has passed since
    /// the last (or `now`: an evaluation begins).
    pub(super) fn heartbeat(&mut self, now: bool) {
        if now || self.heartbeat_at.elapsed() >= Duration::from_secs(1) {
            self.heartbeat_at = Instant::now();
            let _ = self.heartbeat.publish(self.diagnostics());
            self.announce(true);
        }
    }

    /// Says (stderr and /rosout) what DDS Security refused since the last report, if anything.
    pub(super) fn warn_of_security_rejections(&mut self) {
        let now = rustdds::security_rejections();
        if now != self.security_reported {
            self.security_reported = now;
            let rows: Vec<String> = security_rows(now).iter().map(|(_, what, n)| format!("{what}: {n}")).collect();
            self.tools.warn(&format!(
                "DDS Security so far: {} (unauthenticated, unprotected or forged traffic, in this process)",
                rows.join(", ")
            ));
        }
    }

    /// Tells GAs on /kilobots/workers where this worker is and what it runs.
    pub(super) fn announce(&mut self, busy: bool) {
        self.announced_at = Instant::now();
        let _ = self.workers.publish(wire::Worker {
            namespace: self.opts.namespace.as_str().to_string(),
            fingerprint: self.opts.fingerprint.clone(),
            robots: self.robots.len() as u32,
            evaluations: self.evaluations,
            busy,
        });
    }

    /// An answer carrying the drop counts, also sent on /kilobots/diagnostics.
    pub(super) fn answer(&mut self, success: bool, message: String) -> wire::EvaluateResponse {
        self.drops.warn(&self.tools);
        self.warn_of_security_rejections();
        if !success {
            self.tools.warn(&format!("evaluation failed: {message}"));
        }
        let diagnostics = self.diagnostics();
        if let Some(tap) = self.tap.as_mut() {
            tap.diagnostics(&diagnostics);
        }
        let _ = self.diagnostics.publish(diagnostics);
        // The answer counts this evaluation's drops; /kilobots/diagnostics all since start.
        let counts = self.drops.counts_since(&self.evaluation_drops);
        wire::EvaluateResponse {
            success,
            message,
            dropped_topics: counts.iter().map(|c| c.0.clone()).collect(),
            dropped_reasons: counts.iter().map(|c| c.1.clone()).collect(),
            dropped_counts: counts.iter().map(|c| c.2).collect(),
            ..Default::default()
        }
    }
}

/// What DDS Security refused, as rows of the diagnostics: (`(DDS Security)`,
/// what, count), none zero. The counts are rustdds's, over all participants
/// of the process (`evolve --transport ros2` runs every node in one).
fn security_rows(r: rustdds::SecurityRejections) -> Vec<(String, String, u64)> {
    [(r.participants, "participants refused"), (r.submessages, "submessages rejected")]
        .into_iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| ("(DDS Security)".to_string(), what.to_string(), n))
        .collect()
}
