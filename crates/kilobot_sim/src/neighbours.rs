//! Verlet neighbour lists: for each robot, the robots that were within
//! `cutoff + skin` of it when the list was last built, in ascending index
//! order. The list stays a superset of the robots within `cutoff` until some
//! robot has moved more than `skin / 2` since that build (two robots then
//! closed in by at most `skin`), and [`NeighbourList::update`] rebuilds it
//! only then. Robots move about a millimetre a tick, so a list serves many
//! ticks and most ticks need no grid at all.
//!
//! Callers filter the candidates by the exact distance and visit them in the
//! list's ascending order, so what they compute equals an all-pairs loop in
//! index order, whatever the skin, the grid or the moment of the last
//! rebuild: the list changes the speed, never the result.

use crate::grid::Grid;
use crate::isa;
use crate::physics::Pose;

/// Up to this many robots a build measures every pair instead of
/// bucketing them in a grid first.
const ALL_PAIRS_UP_TO: usize = 64;

#[derive(Clone, Debug)]
pub(crate) struct NeighbourList {
    /// (cutoff + skin)^2: who is listed at a build.
    listed2: f64,
    /// (skin / 2)^2: how far a robot may move before the list must be rebuilt.
    slack2: f64,
    /// Room reserved per robot (an upper bound on its neighbours).
    per_robot: usize,
    grid: Grid,
    /// Robot i's neighbours are `items[start[i]..start[i + 1]]`, ascending.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Every listed pair (i, j), i < j, ascending by i, then j: robot i's
    /// neighbours above it, flat, for a pass over pairs without a loop per robot.
    pairs: Vec<(u32, u32)>,
    /// Positions at the last build.
    built_at: Vec<(f64, f64)>,
    /// One robot's candidates during a build.
    scratch: Vec<u32>,
    /// Room for every pair of a small swarm during its all-pairs build.
    all_pairs: Vec<(u32, u32)>,
    valid: bool,
    /// How many times the list was built (for tests and tuning).
    pub(crate) builds: u64,
}

impl NeighbourList {
    /// A list for `robots` robots of radius `radius_m` in a square arena of
    /// side `arena_m` that finds every pair within `cutoff_m`, rebuilt after
    /// a robot moves `skin_m / 2`.
    pub(crate) fn new(arena_m: f64, cutoff_m: f64, skin_m: f64, radius_m: f64, robots: usize) -> NeighbourList {
        let listed = cutoff_m + skin_m;
        // The build grid: cells never narrower than cutoff + skin, so that
        // the 3x3 cells around a robot hold all it lists, and about 4 cells
        // per robot at most (measured best for the old per-tick grid; it
        // also keeps a tiny cutoff from asking for a huge grid).
        let by_size = (arena_m / listed).floor() as usize;
        let by_count = (4.0 * robots as f64).sqrt().ceil() as usize;
        // Discs that do not overlap and whose centres lie within `listed` of
        // a centre all fit inside a circle of radius listed + r: at most
        // ((listed + r) / r)^2 of them. Twice that leaves room for the
        // slight overlaps of a crowd, so that the list never reallocates.
        let packing = ((listed + radius_m) / radius_m).powi(2);
        NeighbourList {
            per_robot: (2.0 * packing).min(1e6) as usize,
            listed2: listed * listed,
            slack2: (skin_m / 2.0) * (skin_m / 2.0),
            grid: Grid::with_dim(arena_m, by_count.min(by_size)),
            start: Vec::new(),
            items: Vec::new(),
            pairs: Vec::new(),
            built_at: Vec::new(),
            scratch: Vec::new(),
            all_pairs: Vec::new(),
            valid: false,
            builds: 0,
        }
    }

    /// Forgets the list: the next [`NeighbourList::update`] rebuilds it (robots were placed anew).
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Makes the list hold, for every robot, every robot now within the
    /// cutoff of it; rebuilds only if needed. Returns whether it rebuilt.
    pub(crate) fn update(&mut self, poses: &[Pose]) -> bool {
        if self.valid && self.built_at.len() == poses.len() && !self.any_moved_too_far(poses) {
            return false;
        }
        self.rebuild(poses);
        true
    }

    fn any_moved_too_far(&self, poses: &[Pose]) -> bool {
        // No early exit: a branch-free "or" over all robots (which the
        // compiler vectorises) is faster than stopping at the first robot
        // for the few dozen robots of a typical swarm. A NaN position
        // (never produced by the physics) compares false: rebuild then too.
        let mut far = false;
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN distance must count as far
        for (p, &(x, y)) in poses.iter().zip(&self.built_at) {
            let (dx, dy) = (p.x - x, p.y - y);
            far |= !(dx * dx + dy * dy <= self.slack2);
        }
        far
    }

    /// Builds the list afresh from `poses`.
    pub(crate) fn rebuild(&mut self, poses: &[Pose]) {
        isa::fastest!(rebuild_v3(self, poses) else self.rebuild_now(poses))
    }

    /// [`NeighbourList::rebuild`]'s work, for both of its copies ([`crate::isa`]).
    #[inline(always)]
    fn rebuild_now(&mut self, poses: &[Pose]) {
        self.built_at.clear();
        self.built_at.extend(poses.iter().map(|p| (p.x, p.y)));
        if poses.len() <= ALL_PAIRS_UP_TO {
            self.rebuild_from_all_pairs();
        } else {
            self.rebuild_from_grid(poses);
        }
        self.valid = true;
        self.builds += 1;
    }

    /// The build of a small swarm: every pair's distance, no grid. The same
    /// list as the grid's (both keep exactly the pairs within cutoff + skin).
    #[inline(always)]
    fn rebuild_from_all_pairs(&mut self) {
        let n = self.built_at.len();
        let NeighbourList { start, items, pairs, listed2, built_at, scratch: next, all_pairs, .. } = self;
        // Every pair is written and kept only if listed (no branch on the
        // distance test), so the buffer has room for all of them plus one
        // (made once: filling it anew was a quarter of a build).
        let room = n * n.saturating_sub(1) / 2 + 1;
        if all_pairs.len() < room {
            all_pairs.resize(room, (0, 0));
        }
        let mut kept = 0;
        for (i, &(xi, yi)) in built_at.iter().enumerate() {
            for (j, &(xj, yj)) in built_at.iter().enumerate().skip(i + 1) {
                let (dx, dy) = (xj - xi, yj - yi);
                all_pairs[kept] = (i as u32, j as u32);
                kept += usize::from(dx * dx + dy * dy <= *listed2);
            }
        }
        pairs.clear();
        pairs.extend_from_slice(&all_pairs[..kept]);
        // Each robot's neighbours from the pairs: robot j hears of i < j in
        // ascending i, then of its own pairs in ascending partner, so every
        // robot's entries come out ascending.
        start.clear();
        start.resize(n + 1, 0);
        for &(i, j) in pairs.iter() {
            start[i as usize + 1] += 1;
            start[j as usize + 1] += 1;
        }
        for k in 1..=n {
            start[k] += start[k - 1];
        }
        items.clear();
        items.resize(2 * kept, 0);
        // Where each robot's next entry goes.
        next.clear();
        next.extend_from_slice(&start[..n]);
        for &(i, j) in pairs.iter() {
            items[next[i as usize] as usize] = j;
            next[i as usize] += 1;
            items[next[j as usize] as usize] = i;
            next[j as usize] += 1;
        }
    }

    #[inline(always)]
    fn rebuild_from_grid(&mut self, poses: &[Pose]) {
        let n = poses.len();
        self.grid.rebuild(poses.iter().map(|p| (p.x, p.y)));
        self.start.clear();
        self.pairs.clear();
        self.items.clear();
        self.items.reserve(n * self.per_robot.min(n.saturating_sub(1)));
        // Each pair is listed twice in `items`, once here.
        self.pairs.reserve(n * self.per_robot.min(n.saturating_sub(1)) / 2);
        self.scratch.resize(n, 0);
        let NeighbourList { grid, start, items, pairs, listed2, scratch, .. } = self;
        for (i, p) in poses.iter().enumerate() {
            let first = items.len();
            start.push(first as u32);
            // Every candidate is written and kept only if listed: no branch
            // on a distance test whose outcome is a coin toss (the grid's
            // cells hold each robot once, so at most n are written).
            let mut kept = 0;
            grid.for_each_near(p.x, p.y, |j| {
                let (dx, dy) = (poses[j].x - p.x, poses[j].y - p.y);
                scratch[kept] = j as u32;
                kept += usize::from(j != i && dx * dx + dy * dy <= *listed2);
            });
            items.extend_from_slice(&scratch[..kept]);
            // A handful of entries in grid order: insertion sort, no allocation.
            let own = &mut items[first..];
            own.sort_unstable();
            let above = &own[own.partition_point(|&j| (j as usize) < i)..];
            pairs.extend(above.iter().map(|&j| (i as u32, j)));
        }
        start.push(items.len() as u32);
        debug_assert_eq!(start.len(), n + 1);
    }

    /// The list as slices, for a loop that reads it often between rebuilds.
    pub(crate) fn view(&self) -> ListView<'_> {
        ListView { pairs: &self.pairs, built_at: &self.built_at, slack2: self.slack2 }
    }

    /// Every listed pair (i, j) with i < j (a superset of the pairs within
    /// the cutoff), ascending by i, then j.
    pub(crate) fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// Every robot within the cutoff of robot i (and maybe some farther), ascending.
    pub(crate) fn of(&self, i: usize) -> &[u32] {
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// A [`NeighbourList`] borrowed as slices ([`NeighbourList::view`]), for
/// a pass over its pairs that checks robots' moves as it goes.
pub(crate) struct ListView<'a> {
    /// As [`NeighbourList::pairs`].
    pub(crate) pairs: &'a [(u32, u32)],
    built_at: &'a [(f64, f64)],
    slack2: f64,
}

impl ListView<'_> {
    /// Whether robot i, now at `pose`, has moved so far since the last build
    /// that the list may miss a pair with it.
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN distance must count as far
    pub(crate) fn moved_too_far(&self, i: usize, pose: &Pose) -> bool {
        let (x, y) = self.built_at[i];
        let (dx, dy) = (pose.x - x, pose.y - y);
        !(dx * dx + dy * dy <= self.slack2)
    }
}

isa::v3_copy!(fn rebuild_v3(list: &mut NeighbourList, poses: &[Pose]) = NeighbourList::rebuild_now);

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute(poses: &[Pose], i: usize, cutoff: f64) -> Vec<u32> {
        (0..poses.len())
            .filter(|&j| j != i && (poses[j].x - poses[i].x).hypot(poses[j].y - poses[i].y) <= cutoff)
            .map(|j| j as u32)
            .collect()
    }

    fn scattered(count: usize, rng: &mut impl Rng) -> Vec<Pose> {
        (0..count)
            .map(|_| Pose { x: rng.random_range(-0.49..0.49), y: rng.random_range(-0.49..0.49), theta: 0.0 })
            .collect()
    }

    #[test]
    fn a_small_swarm_s_all_pairs_build_equals_the_grid_s() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for count in [0, 1, 2, 3, 40, ALL_PAIRS_UP_TO, 150] {
            // Dense enough that most robots have several neighbours.
            let poses = scattered(count, &mut rng);
            let mut by_pairs = NeighbourList::new(1.0, 0.1, 0.04, 0.01, count);
            by_pairs.built_at = poses.iter().map(|p| (p.x, p.y)).collect();
            by_pairs.rebuild_from_all_pairs();
            let mut by_grid = by_pairs.clone();
            by_grid.rebuild_from_grid(&poses);
            assert_eq!(by_pairs.pairs, by_grid.pairs, "{count} robots: pairs");
            assert_eq!(by_pairs.start, by_grid.start, "{count} robots: starts");
            assert_eq!(by_pairs.items, by_grid.items, "{count} robots: lists");
            if count >= 40 {
                assert!(by_pairs.pairs.len() > count, "{count} robots: too few pairs to test anything");
            }
        }
    }

    #[test]
    fn always_a_sorted_superset_of_the_robots_within_the_cutoff() {
        // A swarm built by the grid and one built from all pairs.
        for count in [300, ALL_PAIRS_UP_TO] {
            superset_over_200_steps(count);
        }
    }

    fn superset_over_200_steps(count: usize) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut poses = scattered(count, &mut rng);
        let (cutoff, skin) = (0.05, 0.02);
        let mut list = NeighbourList::new(1.0, cutoff, skin, 0.01, poses.len());
        let mut rebuilds = 0;
        for _ in 0..200 {
            for p in poses.iter_mut() {
                p.x = (p.x + rng.random_range(-0.002..0.002)).clamp(-0.5, 0.5);
                p.y = (p.y + rng.random_range(-0.002..0.002)).clamp(-0.5, 0.5);
            }
            rebuilds += usize::from(list.update(&poses));
            for i in 0..poses.len() {
                let of = list.of(i);
                assert!(of.windows(2).all(|w| w[0] < w[1]), "robot {i}: not ascending");
                let within: Vec<u32> = of
                    .iter()
                    .copied()
                    .filter(|&j| (poses[j as usize].x - poses[i].x).hypot(poses[j as usize].y - poses[i].y) <= cutoff)
                    .collect();
                assert_eq!(within, brute(&poses, i, cutoff), "robot {i}");
            }
            // The pairs are every (i, j) of the lists with i < j, ascending.
            let pairs: Vec<(u32, u32)> = (0..poses.len())
                .flat_map(|i| list.of(i).iter().filter(move |&&j| j as usize > i).map(move |&j| (i as u32, j)))
                .collect();
            assert_eq!(list.pairs(), &pairs[..]);
        }
        // Each robot drifts ~1.6 mm a step; the list must have been reused most of the time.
        assert!(rebuilds > 1 && rebuilds < 100, "{rebuilds} rebuilds in 200 steps");
    }
}
