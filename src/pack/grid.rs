//! A uniform grid of cells for the neighbour queries of the placement and the separation.

/// A uniform grid of cells for neighbour queries among up to 2³² points.
pub(super) struct Grid {
    lo: [f64; 3],
    inv_h: [f64; 3],
    dims: [usize; 3],
    head: Vec<u32>,
    next: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Grid {
    /// Cells at least `h` wide along each axis covering the box `[lo, hi]`. Points outside
    /// the box go to the edge cells, which keeps the 27-cell queries complete.
    pub(super) fn new(lo: [f64; 3], hi: [f64; 3], h: f64) -> Grid {
        // At most MAX_CELLS cells: wider cells keep the queries correct, only slower.
        const MAX_CELLS: f64 = (1u64 << 24) as f64;
        let count = |h: f64| [0, 1, 2].map(|d| ((hi[d] - lo[d]) / h).floor().clamp(1.0, 1e9));
        let mut h = h;
        while count(h).iter().product::<f64>() > MAX_CELLS {
            h *= 1.25;
        }
        let dims = count(h).map(|c| c as usize);
        // dims[d] cells of width (hi − lo)/dims[d] ≥ h span the box.
        let inv_h = [0, 1, 2].map(|d| dims[d] as f64 / (hi[d] - lo[d]).max(h));
        Grid { lo, inv_h, dims, head: vec![NONE; dims[0] * dims[1] * dims[2]], next: Vec::new() }
    }

    fn coord(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|d| {
            let c = ((p[d] - self.lo[d]) * self.inv_h[d]).floor();
            if c < 0.0 {
                0
            } else {
                (c as usize).min(self.dims[d] - 1)
            }
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Adds point `k` (points must be added with k = 0, 1, 2, …).
    pub(super) fn insert(&mut self, p: [f64; 3], k: u32) {
        let cell = self.index(self.coord(p));
        debug_assert_eq!(self.next.len(), k as usize);
        self.next.push(self.head[cell]);
        self.head[cell] = k;
    }

    /// Calls `f` with every point in the 27 cells around `p`.
    pub(super) fn for_each_near(&self, p: [f64; 3], mut f: impl FnMut(u32)) {
        let c = self.coord(p);
        let range = |d: usize| c[d].saturating_sub(1)..=(c[d] + 1).min(self.dims[d] - 1);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let mut k = self.head[self.index([x, y, z])];
                    while k != NONE {
                        f(k);
                        k = self.next[k as usize];
                    }
                }
            }
        }
    }

    /// Whether any stored point is closer than `sqrt(d2)` to `p` (`d2` ≤ cell width²).
    pub(super) fn any_within(&self, p: [f64; 3], d2: f64, points: &[[f64; 3]]) -> bool {
        let mut hit = false;
        self.for_each_near(p, |k| {
            let q = points[k as usize];
            if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2) < d2 {
                hit = true;
            }
        });
        hit
    }
}
