//! Seeded, separate random streams.
//!
//! Every random draw of an evaluation comes from one of a few named streams,
//! each seeded from (trial seed, stream, evaluation index) by a SplitMix64
//! mix. Changing how much noise is drawn therefore never moves the
//! placements, and evaluation `g` of a trial is the same whether or not the
//! evaluations before it ran in this process.

use serde::{Deserialize, Serialize};

/// The independent random streams of one trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    Placement = 1,
    LightNoise = 2,
    DistanceNoise = 3,
    Comm = 4,
    Ga = 5,
}

/// SplitMix64's finaliser: a bijective, well-mixing map on u64.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of `stream` for evaluation `index` of the trial seeded `master`.
pub fn stream_seed(master: u64, stream: Stream, index: u64) -> u64 {
    let golden = 0x9e37_79b9_7f4a_7c15_u64;
    mix(mix(mix(master.wrapping_add(golden)) ^ (stream as u64).wrapping_mul(golden)) ^ index.wrapping_mul(golden))
}

/// Which evaluation of which trial: the seed of everything random in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EvaluationSeed {
    /// The trial's master seed.
    pub trial_seed: u64,
    /// The evaluation's number within the trial (generation * evaluations per generation + k).
    pub index: u64,
}

impl EvaluationSeed {
    pub fn stream(&self, stream: Stream) -> u64 {
        stream_seed(self.trial_seed, stream, self.index)
    }
}
