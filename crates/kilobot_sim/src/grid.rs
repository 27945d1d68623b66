//! A uniform grid over the arena for neighbour queries: cost linear in the
//! number of robots, no all-pairs loop.

/// Robots bucketed by cell; rebuilt from positions with a counting sort that
/// reuses its buffers (no allocation once warm).
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    inv_cell: f64,
    half: f64,
    dim: usize,
    cell_start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
}

impl Grid {
    /// A grid over a square arena of side `arena_m` whose cells are at least `min_cell_m` wide.
    pub(crate) fn new(arena_m: f64, min_cell_m: f64) -> Grid {
        Grid::with_dim(arena_m, (arena_m / min_cell_m).floor() as usize)
    }

    /// A grid of `dim` x `dim` cells (clamped to 1..=4096) over a square arena of side `arena_m`.
    pub(crate) fn with_dim(arena_m: f64, dim: usize) -> Grid {
        let dim = dim.clamp(1, 4096);
        Grid {
            inv_cell: dim as f64 / arena_m,
            half: arena_m / 2.0,
            dim,
            cell_start: vec![0; dim * dim + 1],
            items: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    /// The cell column (or row) of coordinate `v`, clamped into the grid.
    /// `as usize` truncates, which is floor for the non-negative values it
    /// keeps (negative and NaN become 0), and avoids a libm call per robot.
    fn coord(&self, v: f64) -> usize {
        (((v + self.half) * self.inv_cell) as usize).min(self.dim - 1)
    }

    /// Re-buckets all robots at `positions`.
    pub(crate) fn rebuild(&mut self, positions: impl ExactSizeIterator<Item = (f64, f64)>) {
        let n = positions.len();
        self.cell_of.clear();
        self.cell_start.iter_mut().for_each(|c| *c = 0);
        for (x, y) in positions {
            let c = self.coord(y) * self.dim + self.coord(x);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        // Running sum without indexing: no bounds checks, no reload of the
        // previous cell (the prefix sum was a quarter of a rebuild).
        let mut acc = 0;
        for c in self.cell_start.iter_mut() {
            acc += *c;
            *c = acc;
        }
        self.items.resize(n, 0);
        // Fill cells back to front so that items stay in robot order inside a cell.
        for i in (0..n).rev() {
            let c = self.cell_of[i] as usize;
            let slot = &mut self.cell_start[c + 1];
            *slot -= 1;
            self.items[*slot as usize] = i as u32;
        }
        // cell_start[c + 1] now holds the start of cell c: shift it down by one
        // and put the total at the end.
        self.cell_start.rotate_left(1);
        let last = self.cell_start.len() - 1;
        self.cell_start[last] = n as u32;
    }

    /// Calls `f(j)` for every robot j in the 3x3 cells around (x, y): a
    /// superset of those within one cell width of it.
    pub(crate) fn for_each_near(&self, x: f64, y: f64, mut f: impl FnMut(usize)) {
        let (cx, cy) = (self.coord(x), self.coord(y));
        for gy in cy.saturating_sub(1)..=(cy + 1).min(self.dim - 1) {
            let row = gy * self.dim;
            let (a, b) = (row + cx.saturating_sub(1), row + (cx + 1).min(self.dim - 1));
            let (start, end) = (self.cell_start[a] as usize, self.cell_start[b + 1] as usize);
            for &j in &self.items[start..end] {
                f(j as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_query_finds_exactly_the_brute_force_neighbours() {
        let pts: Vec<(f64, f64)> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.618_033_988_75;
                ((t.fract() - 0.5) * 0.98, ((t * 7.3).fract() - 0.5) * 0.98)
            })
            .collect();
        let mut g = Grid::new(1.0, 0.1);
        g.rebuild(pts.iter().copied());
        for (i, &(x, y)) in pts.iter().enumerate() {
            let mut found = vec![];
            g.for_each_near(x, y, |j| {
                if j != i && (pts[j].0 - x).hypot(pts[j].1 - y) <= 0.1 {
                    found.push(j)
                }
            });
            found.sort();
            let brute: Vec<usize> =
                (0..pts.len()).filter(|&j| j != i && (pts[j].0 - x).hypot(pts[j].1 - y) <= 0.1).collect();
            assert_eq!(found, brute, "robot {i}");
        }
    }
}
