//! The statistics a comparison of setups reports: the mean of a metric
//! over trials with a 95% bootstrap interval, and for two setups a test fit
//! for the design with its effect size, the p-values of a family of tests
//! Holm-corrected.
//!
//! - Trials paired by seed (the same trial seeds on both sides): the
//!   Wilcoxon signed-rank test on the differences, two-sided, zero
//!   differences dropped; the exact distribution up to 50 pairs when no
//!   difference is zero (with ties, W+ rounded outward, so p only grows),
//!   the normal approximation with the tie correction otherwise.
//!   Effect: the matched-pairs rank-biserial correlation (W+ - W-) / (W+ + W-).
//! - Otherwise: the Mann-Whitney U test, two-sided; exact without ties when
//!   either sample has at most 8 values (and the other at most 100, which
//!   bounds the exact table), else the normal approximation with the tie
//!   and continuity corrections. Effect: the rank-biserial
//!   correlation 2 U / (n1 n2) - 1, P(x > y) - P(x < y).
//!
//! These are the methods SciPy's `wilcoxon` and `mannwhitneyu` choose by
//! default; the unit tests hold their answers on fixed data.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use statrs::distribution::{ContinuousCDF, Normal};

/// Resamples of the bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// The bootstrap's seed: the same data always give the same interval.
const BOOTSTRAP_SEED: u64 = 0x5eed_b007;

/// A mean and its 95% percentile-bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanInterval {
    pub mean: f64,
    pub low: f64,
    pub high: f64,
}

impl MeanInterval {
    /// "mean [low, high]" with `digits` decimals, as the tables show it.
    pub fn show(&self, digits: usize) -> String {
        format!("{:.digits$} [{:.digits$}, {:.digits$}]", self.mean, self.low, self.high)
    }
}

/// The mean of `values` and the 2.5th and 97.5th percentiles of the means
/// of [`BOOTSTRAP_RESAMPLES`] resamples with replacement. NaN for no values.
pub fn bootstrap_mean(values: &[f64]) -> MeanInterval {
    let n = values.len();
    if n == 0 {
        return MeanInterval { mean: f64::NAN, low: f64::NAN, high: f64::NAN };
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let mut rng = Pcg64Mcg::seed_from_u64(BOOTSTRAP_SEED);
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    MeanInterval { mean, low: quantile(&means, 0.025), high: quantile(&means, 0.975) }
}

/// The `q` quantile of sorted `v`, linearly interpolated (NumPy's default).
fn quantile(v: &[f64], q: f64) -> f64 {
    let at = q * (v.len() - 1) as f64;
    let (i, frac) = (at.floor() as usize, at - at.floor());
    if i + 1 < v.len() { v[i] + frac * (v[i + 1] - v[i]) } else { v[i] }
}

/// Two samples' values as pairs, in key order, when each side has every
/// key once and both have the same keys (the trials of two setups paired by
/// their seeds); `None` when they do not pair up.
pub fn paired_by_key<K: Ord + Clone>(a: &[(K, f64)], b: &[(K, f64)]) -> Option<(Vec<f64>, Vec<f64>)> {
    let sorted = |v: &[(K, f64)]| {
        let mut v = v.to_vec();
        v.sort_by(|x, y| x.0.cmp(&y.0));
        v.windows(2).all(|w| w[0].0 != w[1].0).then_some(v)
    };
    let (a, b) = (sorted(a)?, sorted(b)?);
    let same = a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| x.0 == y.0);
    same.then(|| (a.into_iter().map(|p| p.1).collect(), b.into_iter().map(|p| p.1).collect()))
}

/// A p-value as the tables show it.
pub fn show_p(p: f64) -> String {
    if p < 1e-4 { format!("{p:.1e}") } else { format!("{p:.4}") }
}

/// Which test a comparison ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Test {
    WilcoxonSignedRank,
    MannWhitneyU,
}

impl Test {
    pub fn name(self) -> &'static str {
        match self {
            Test::WilcoxonSignedRank => "Wilcoxon signed-rank",
            Test::MannWhitneyU => "Mann-Whitney U",
        }
    }
}

/// A two-sided test of x against y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestOutcome {
    pub test: Test,
    /// W+ (the sum of the ranks of the positive differences x - y) or U of x.
    pub statistic: f64,
    pub p: f64,
    /// The rank-biserial correlation: positive when x tends to be larger.
    pub effect: f64,
    /// Pairs used (zero differences dropped), or the two sample sizes.
    pub n: (usize, usize),
    /// Whether p comes from the exact distribution.
    pub exact: bool,
}

impl TestOutcome {
    /// The outcome of `test` on samples of sizes `n`, from (statistic, p, effect, exact).
    fn of(test: Test, n: (usize, usize)) -> impl Fn(f64, f64, f64, bool) -> TestOutcome {
        move |statistic, p, effect, exact| TestOutcome { test, statistic, p, effect, n, exact }
    }
}

/// Ranks (1-based, ties given their mean rank) of `v`, and the sizes of
/// the groups of ties.
fn ranks(v: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && v[order[j]] == v[order[i]] {
            j += 1;
        }
        let mean_rank = (i + j + 1) as f64 / 2.0;
        for &k in &order[i..j] {
            r[k] = mean_rank;
        }
        if j - i > 1 {
            ties.push(j - i);
        }
        i = j;
    }
    (r, ties)
}

/// Sum over tie groups of t^3 - t.
fn tie_term(ties: &[usize]) -> f64 {
    ties.iter().map(|&t| (t * t * t - t) as f64).sum()
}

/// Two-sided p of a standardised statistic `z` under the normal approximation.
fn normal_two_sided(z: f64) -> f64 {
    let n = Normal::new(0.0, 1.0).expect("the standard normal");
    (2.0 * n.sf(z.abs())).min(1.0)
}

/// The Wilcoxon signed-rank test of the pairs (x_i, y_i).
///
/// # Panics
/// If `x` and `y` differ in length (they are pairs).
pub fn wilcoxon_signed_rank(x: &[f64], y: &[f64]) -> TestOutcome {
    assert_eq!(x.len(), y.len(), "a paired test needs pairs");
    let all: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    let zeros = all.contains(&0.0);
    let d: Vec<f64> = all.iter().copied().filter(|d| *d != 0.0).collect();
    let n = d.len();
    let outcome = TestOutcome::of(Test::WilcoxonSignedRank, (n, n));
    if n == 0 {
        return outcome(0.0, 1.0, 0.0, true);
    }
    let (r, ties) = ranks(&d.iter().map(|d| d.abs()).collect::<Vec<_>>());
    // A sum of no ranks is -0.0 in Rust; + 0.0 makes it the 0 a table prints.
    let w_plus: f64 = r.iter().zip(&d).filter(|(_, d)| **d > 0.0).map(|(r, _)| r).sum::<f64>() + 0.0;
    let total = (n * (n + 1)) as f64 / 2.0;
    let effect = (2.0 * w_plus - total) / total;
    if !zeros && all.len() <= 50 {
        // The exact distribution of W+: the number of subsets of {1..n}
        // with each rank sum, over 2^n.
        let max = n * (n + 1) / 2;
        let mut counts = vec![0.0_f64; max + 1];
        counts[0] = 1.0;
        for k in 1..=n {
            for s in (k..=max).rev() {
                counts[s] += counts[s - k];
            }
        }
        let subsets = 2f64.powi(n as i32);
        // With ties W+ may be a half: rounded up for P(W+ <= w), down for P(W+ >= w).
        let below: f64 = counts[..=(w_plus.ceil() as usize).min(max)].iter().sum::<f64>() / subsets;
        let above: f64 = counts[w_plus.floor() as usize..].iter().sum::<f64>() / subsets;
        return outcome(w_plus, (2.0 * below.min(above)).min(1.0), effect, true);
    }
    let mean = total / 2.0;
    let var = (n * (n + 1) * (2 * n + 1)) as f64 / 24.0 - tie_term(&ties) / 48.0;
    let p = if var > 0.0 { normal_two_sided((w_plus - mean) / var.sqrt()) } else { 1.0 };
    outcome(w_plus, p, effect, false)
}

/// The Mann-Whitney U test of sample `x` against sample `y`.
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> TestOutcome {
    let (n1, n2) = (x.len(), y.len());
    let outcome = TestOutcome::of(Test::MannWhitneyU, (n1, n2));
    if n1 == 0 || n2 == 0 {
        return outcome(f64::NAN, f64::NAN, f64::NAN, false);
    }
    let all: Vec<f64> = x.iter().chain(y).copied().collect();
    let (r, ties) = ranks(&all);
    let r1: f64 = r[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let prod = (n1 * n2) as f64;
    let effect = 2.0 * u1 / prod - 1.0;
    if ties.is_empty() && n1.min(n2) <= 8 && n1.max(n2) <= 100 {
        // The exact distribution of U: f(i, j, u) arrangements of i x's and
        // j y's with u (x, y) pairs where x > y, built over j.
        let max = n1 * n2;
        let mut f = vec![vec![vec![0.0_f64; max + 1]; n2 + 1]; n1 + 1];
        for i in 0..=n1 {
            for j in 0..=n2 {
                if i == 0 || j == 0 {
                    f[i][j][0] = 1.0;
                    continue;
                }
                for u in 0..=i * j {
                    // The largest value is an x (it beats all j y's) or a y.
                    let with_x = if u >= j { f[i - 1][j][u - j] } else { 0.0 };
                    f[i][j][u] = with_x + f[i][j - 1][u];
                }
            }
        }
        let total: f64 = f[n1][n2].iter().sum();
        let u = u1.round() as usize;
        let below = f[n1][n2][..=u].iter().sum::<f64>() / total;
        let above = f[n1][n2][u..].iter().sum::<f64>() / total;
        return outcome(u1, (2.0 * below.min(above)).min(1.0), effect, true);
    }
    let n = (n1 + n2) as f64;
    let mean = prod / 2.0;
    let var = prod / 12.0 * ((n + 1.0) - tie_term(&ties) / (n * (n - 1.0)));
    let p = if var > 0.0 {
        // Continuity: half a step toward the mean.
        let z = ((u1 - mean).abs() - 0.5).max(0.0) / var.sqrt();
        normal_two_sided(z)
    } else {
        1.0
    };
    outcome(u1, p, effect, false)
}

/// Holm's step-down adjustment of a family of p-values (NaN stays NaN and
/// is not counted in the family).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut adjusted = vec![f64::NAN; p.len()];
    let mut running = 0.0_f64;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    //! Reference values from SciPy 1.14.1 on the same data
    //! (`scipy.stats.wilcoxon(x, y)`, `scipy.stats.mannwhitneyu(x, y)`, both
    //! with their defaults); Holm worked out by hand from its definition.
    use super::*;

    fn close(a: f64, b: f64, what: &str) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{what}: {a} against {b}");
    }

    #[test]
    fn wilcoxon_matches_scipy_exact_and_with_ties() {
        // No ties, 10 pairs: the exact distribution.
        let x = [0.21, 0.35, 0.18, 0.44, 0.29, 0.31, 0.27, 0.40, 0.25, 0.33];
        let y = [0.12, 0.30, 0.20, 0.31, 0.11, 0.26, 0.16, 0.32, 0.24, 0.19];
        let t = wilcoxon_signed_rank(&x, &y);
        assert!(t.exact);
        close(t.statistic, SCIPY_WILCOXON_EXACT.0, "W+");
        close(t.p, SCIPY_WILCOXON_EXACT.1, "exact p");
        // Ties among the differences and one zero: the normal approximation.
        let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let y = [0.0, 1.0, 3.0, 2.0, 4.0, 7.0, 5.0, 9.0];
        let t = wilcoxon_signed_rank(&x, &y);
        assert!(!t.exact);
        assert_eq!(t.n.0, 7, "the zero difference is dropped");
        close(t.statistic, SCIPY_WILCOXON_TIES.0, "W+ with ties");
        close(t.p, SCIPY_WILCOXON_TIES.1, "approximate p");
        assert!(t.effect > 0.0, "x is mostly larger");
    }

    #[test]
    fn wilcoxon_with_every_difference_negative_has_w_plus_0_not_minus_0() {
        let t = wilcoxon_signed_rank(&[0.1, 0.2, 0.3, 0.4, 0.5], &[0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(format!("{:.1}", t.statistic), "0.0");
        close(t.p, 0.0625, "the smallest exact p of 5 pairs");
    }

    #[test]
    fn mann_whitney_matches_scipy_exact_and_approximate() {
        let x = [0.8, 0.6, 0.9, 0.75, 0.7];
        let y = [0.5, 0.65, 0.4, 0.55, 0.3, 0.62];
        let t = mann_whitney_u(&x, &y);
        assert!(t.exact);
        close(t.statistic, SCIPY_MWU_EXACT.0, "U exact");
        close(t.p, SCIPY_MWU_EXACT.1, "exact p");
        // Ten trials a side, with ties: the normal approximation.
        let x = [0.19, 0.25, 0.12, 0.30, 0.22, 0.19, 0.28, 0.15, 0.24, 0.21];
        let y = [0.12, 0.10, 0.14, 0.12, 0.09, 0.19, 0.11, 0.13, 0.08, 0.16];
        let t = mann_whitney_u(&x, &y);
        assert!(!t.exact);
        close(t.statistic, SCIPY_MWU_TIES.0, "U with ties");
        close(t.p, SCIPY_MWU_TIES.1, "approximate p");
        close(t.effect, 2.0 * SCIPY_MWU_TIES.0 / 100.0 - 1.0, "rank-biserial");
    }

    #[test]
    fn samples_pair_by_key_only_when_both_have_the_same_keys_once() {
        let a = [(2, 0.2), (1, 0.1)];
        assert_eq!(paired_by_key(&a, &[(1, 1.0), (2, 2.0)]), Some((vec![0.1, 0.2], vec![1.0, 2.0])));
        assert_eq!(paired_by_key(&a, &[(1, 1.0), (3, 3.0)]), None);
        assert_eq!(paired_by_key(&a, &[(1, 1.0)]), None);
        assert_eq!(paired_by_key(&[(1, 0.1), (1, 0.2)], &[(1, 1.0), (1, 2.0)]), None);
    }

    #[test]
    fn holm_steps_down_and_keeps_the_order() {
        let p = [0.01, 0.04, 0.03, f64::NAN, 0.005];
        let h = holm(&p);
        // Sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1, kept monotone.
        let want = [0.03, 0.06, 0.06, f64::NAN, 0.02];
        for (a, b) in h.iter().zip(want) {
            if b.is_nan() {
                assert!(a.is_nan());
            } else {
                close(*a, b, "Holm");
            }
        }
        assert_eq!(holm(&[0.6, 0.9]), vec![1.0, 1.0], "capped at 1");
    }

    #[test]
    fn the_bootstrap_interval_holds_the_mean_and_repeats_itself() {
        let v = [0.21, 0.35, 0.18, 0.44, 0.29, 0.31, 0.27, 0.40, 0.25, 0.33];
        let a = bootstrap_mean(&v);
        close(a.mean, 0.303, "mean");
        assert!(a.low < a.mean && a.mean < a.high, "{a:?}");
        // A mean of 10 values with SD 0.077: the 95% interval is about
        // 2 x 1.96 x 0.077 / sqrt(10) = 0.095 wide.
        assert!((a.high - a.low - 0.095).abs() < 0.02, "{a:?}");
        assert_eq!(a, bootstrap_mean(&v), "seeded: the same interval every time");
        let one = bootstrap_mean(&[0.5]);
        assert_eq!((one.low, one.high), (0.5, 0.5));
        assert!(bootstrap_mean(&[]).mean.is_nan());
    }

    /// (statistic, p) from SciPy 1.14.1 for the data of the tests above.
    /// W+ is `wilcoxon(x, y, alternative="greater").statistic`.
    const SCIPY_WILCOXON_EXACT: (f64, f64) = (53.0, 0.005859375);
    const SCIPY_WILCOXON_TIES: (f64, f64) = (22.0, 0.15972433841626588);
    const SCIPY_MWU_EXACT: (f64, f64) = (28.0, 0.017316017316017316);
    const SCIPY_MWU_TIES: (f64, f64) = (92.0, 0.001651904782819623);
}
