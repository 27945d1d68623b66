//! The arithmetic kernels of the core's hot loops, public so that a core
//! of another layout (`benches/core_prototype`) computes the same
//! arithmetic as this one: the radio's nearest-four merge, the drive's
//! small-angle rotation and the push that separates two overlapping robots.

use kilobot_controller::MAX_MESSAGES;

/// Keeps `heard` the nearest [`MAX_MESSAGES`] squared distances offered so
/// far, ascending (unfilled slots infinite), so that `heard[..cap]` are the
/// nearest `cap` for every `cap`. Without a branch: each slot becomes the
/// smaller of itself and the larger of the slot before and `d2` (the sorted
/// merge of one new value into a sorted array; a unit test compares it with
/// an insertion). `d2` is never NaN (positions are finite); `less` and
/// `more` are one `minsd`/`maxsd` each, where `f64::min` and `f64::max`
/// also handle NaN.
#[inline(always)]
pub fn offer_nearest(heard: &mut [f64; MAX_MESSAGES], d2: f64) {
    let less = |a: f64, b: f64| if a < b { a } else { b };
    let more = |a: f64, b: f64| if a > b { a } else { b };
    let h = *heard;
    // `+ 0.0` changes no value here (none is -0), but keeps the stores
    // plain: without it, the x86-64-v3 copy stores only the changed slots
    // (`vmaskmovpd`), which stalls the next load of the same slots and made
    // that copy slower than the baseline (BENCHMARKS.md, "Core throughput").
    heard[0] = less(h[0], d2) + 0.0;
    for k in 1..MAX_MESSAGES {
        heard[k] = less(h[k], more(h[k - 1], d2)) + 0.0;
    }
}

/// The Taylor series of cos and sin, for |a| <= 0.1 rad only.
#[inline(always)]
pub fn cos_sin_series(a: f64) -> (f64, f64) {
    // Multiplications by the reciprocals: divisions by constants stay
    // divisions in IEEE arithmetic, and eight of them were a tenth of a step.
    let a2 = a * a;
    let cos = 1.0 - a2 * 0.5 * (1.0 - a2 * (1.0 / 12.0) * (1.0 - a2 * (1.0 / 30.0) * (1.0 - a2 * (1.0 / 56.0))));
    let sin = a
        * (1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0) * (1.0 - a2 * (1.0 / 42.0) * (1.0 - a2 * (1.0 / 72.0)))));
    (cos, sin)
}

/// The push that robot j gets (and robot i gets negated) when the two,
/// `(dx, dy)` = j - i apart with `d2 = dx^2 + dy^2`, overlap closer than
/// `min`: each moves half the overlap along the line between the centres;
/// coincident centres are pushed apart along x, i to the left.
#[inline(always)]
pub fn separation(dx: f64, dy: f64, d2: f64, min: f64) -> (f64, f64) {
    let d = d2.sqrt();
    let (ux, uy) = if d > 1e-12 { (dx / d, dy / d) } else { (1.0, 0.0) };
    let push = 0.5 * (min - d);
    (push * ux, push * uy)
}
