//! Contact detection: the cell search, the Verlet skin list with its rebuild criterion, the
//! tangential-spring table carried across rebuilds, and the deterministic accumulation
//! order.
//!
//! * Pairs are stored as structure-of-arrays `(first, second)` of storage slots with
//!   `first < second`, sorted by `(first, second)`, so the kernel streams through memory.
//!   Their key is `first << 32 | second`.
//! * Swapping the two particles of a pair negates its force exactly (every operation of the
//!   kernel is symmetric), so the orientation only decides the sign: the tangential spring
//!   is stored in the list's orientation and negated when a Morton re-sort flips a pair.
//! * The forces on a particle are summed in ascending order of the partner's slot (the
//!   [`Csr`] index), so for a given storage order the trajectory does not depend on how the
//!   list was built or on which candidates are not in contact (they contribute `±0.0`, which
//!   leaves a sum that started at `+0.0` unchanged). The storage order itself follows a
//!   Morton re-sort rule that depends on the motion only (`World`), the same for the skin
//!   list and the every-step search.

use granula_kernels::particles::Particles;
use granula_kernels::reference::WallBody;
use granula_kernels::walls::WallShape;
use granula_kernels::vec3::Vec3;

use crate::team::{Disjoint, Team};
use std::ops::Range;

/// Key of a pair of slots `a < b`, or of particle (stable id) `a` with wall `b`.
#[inline]
pub fn contact_key(a: u32, b: u32) -> u64 {
    ((a as u64) << 32) | b as u64
}

/// Positions, radii and stable ids as plain slices.
#[derive(Clone, Copy)]
pub struct Spheres<'a> {
    /// Centres, m.
    pub x: &'a [f64],
    /// Centres, m.
    pub y: &'a [f64],
    /// Centres, m.
    pub z: &'a [f64],
    /// Radii, m.
    pub radius: &'a [f64],
    /// Stable ids.
    pub id: &'a [u32],
}

impl<'a> Spheres<'a> {
    /// The spheres of a particle store.
    pub fn of(p: &'a Particles) -> Self {
        Spheres { x: &p.x, y: &p.y, z: &p.z, radius: &p.radius, id: &p.id }
    }
}

/// Upper bound on grid cells per sphere: a runaway sphere enlarges the cells instead of
/// the memory (the search stays correct, only slower).
const CELLS_PER_SPHERE: usize = 8;

/// Reusable buffers of the cell search (no allocation once they have grown).
#[derive(Debug, Default, Clone)]
pub struct CellSearch {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    fill: Vec<u32>,
    partners: Vec<u32>,
    /// Pairs found by each member of the team: lower slots, higher slots (buffers longer
    /// than what was found, kept grown), and the number found.
    found: Vec<(Vec<u32>, Vec<u32>, usize)>,
    first_start: Vec<u32>,
    /// Centres, radii and slots in cell order, so the scan of a cell streams memory.
    binned_x: Vec<f64>,
    binned_y: Vec<f64>,
    binned_z: Vec<f64>,
    binned_r: Vec<f64>,
    binned_slot: Vec<u32>,
}

impl CellSearch {
    /// All pairs of slots `a < b` with `|x_a − x_b| < R_a + R_b + margin`, appended to
    /// `first`, `second` (cleared first) sorted by `(a, b)`, with their keys.
    ///
    /// Cells are at least `2 R_max + margin` wide, the largest distance at which two
    /// spheres can be listed, so every partner is in the 27 cells around a sphere's own,
    /// whatever the radii (polydisperse packings included).
    pub fn find(&mut self, s: Spheres<'_>, margin: f64, first: &mut Vec<u32>, second: &mut Vec<u32>, keys: &mut Vec<u64>) {
        self.find_with(None, s, margin, first, second, keys);
    }

    /// [`CellSearch::find`] with the scan of the cells split over the members of `team`
    /// (by ranges of cells holding equal numbers of spheres). The list is the same for any
    /// team: it is sorted by `(a, b)` whichever member found a pair.
    pub fn find_with(&mut self, team: Option<&Team>, s: Spheres<'_>, margin: f64, first: &mut Vec<u32>, second: &mut Vec<u32>, keys: &mut Vec<u64>) {
        first.clear();
        second.clear();
        keys.clear();
        let n = s.x.len();
        if n < 2 {
            return;
        }
        let r_max = s.radius.iter().fold(0.0f64, |a, &b| a.max(b));
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for k in 0..n {
            for (d, c) in [s.x[k], s.y[k], s.z[k]].into_iter().enumerate() {
                lo[d] = lo[d].min(c);
                hi[d] = hi[d].max(c);
            }
        }
        // Cells a hair wider than the largest listing distance: two centres closer than that
        // then land in neighbouring cells even after the rounding of `(x − lo)/h`.
        let mut h = (2.0 * r_max + margin) * (1.0 + 1e-9);
        // Counted in f64 until the grid is small enough: a sphere flung 1e20 m away by an
        // unstable step must coarsen the grid, not overflow a cell count.
        let dims = |h: f64| -> [f64; 3] {
            core::array::from_fn(|d| {
                let c = ((hi[d] - lo[d]) / h).floor();
                if c.is_finite() && c >= 0.0 { c + 1.0 } else { 1.0 }
            })
        };
        let mut dim_f = dims(h);
        while dim_f.iter().product::<f64>() > (CELLS_PER_SPHERE * n) as f64 {
            h *= 2.0;
            dim_f = dims(h);
        }
        let dim = dim_f.map(|c| c as usize);
        let cells = dim[0] * dim[1] * dim[2];
        let inv_h = 1.0 / h;
        let cell3 = |k: usize| -> [usize; 3] {
            let c = [s.x[k], s.y[k], s.z[k]];
            core::array::from_fn(|d| (((c[d] - lo[d]) * inv_h) as usize).min(dim[d] - 1))
        };
        self.cell_of.clear();
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        for k in 0..n {
            let c = cell3(k);
            let idx = (c[2] * dim[1] + c[1]) * dim[0] + c[0];
            self.cell_of.push(idx as u32);
            self.cell_start[idx + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // Every entry of these buffers is overwritten below: resize only (no clearing).
        for col in [&mut self.binned_x, &mut self.binned_y, &mut self.binned_z, &mut self.binned_r] {
            col.resize(n, 0.0);
        }
        self.binned_slot.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start);
        for k in 0..n {
            let c = self.cell_of[k] as usize;
            let q = self.fill[c] as usize;
            self.fill[c] += 1;
            self.binned_x[q] = s.x[k];
            self.binned_y[q] = s.y[k];
            self.binned_z[q] = s.z[k];
            self.binned_r[q] = s.radius[k];
            self.binned_slot[q] = k as u32;
        }
        // Half stencil: each sphere against the later spheres of its own cell and every sphere
        // of the 13 cells "after" it (+x; the row +y; the three rows of the layer +z), so
        // each pair is met once. Those cells form at most 5 contiguous ranges of the binned
        // order.
        let (dx, dy, dz) = (dim[0], dim[1], dim[2]);
        let start = &self.cell_start;
        let forward_ranges = |cx: usize, cy: usize, cz: usize| -> ([(usize, usize); 5], usize) {
            let c = (cz * dy + cy) * dx + cx;
            let mut ranges = [(0usize, 0usize); 5];
            let mut count = 0;
            let x0 = cx.saturating_sub(1);
            let x1 = (cx + 1).min(dx - 1);
            if cx + 1 < dx {
                ranges[count] = (start[c + 1] as usize, start[c + 2] as usize);
                count += 1;
            }
            if cy + 1 < dy {
                let row = (cz * dy + cy + 1) * dx;
                ranges[count] = (start[row + x0] as usize, start[row + x1 + 1] as usize);
                count += 1;
            }
            if cz + 1 < dz {
                for ny in cy.saturating_sub(1)..=(cy + 1).min(dy - 1) {
                    let row = ((cz + 1) * dy + ny) * dx;
                    ranges[count] = (start[row + x0] as usize, start[row + x1 + 1] as usize);
                    count += 1;
                }
            }
            (ranges, count)
        };
        // The compaction below writes every candidate before testing it, so the buffers need
        // room for one sphere's candidates beyond what was found (at most n more: memory stays
        // bounded even when a runaway sphere makes the cells huge).
        let (bx, by, bz, br, bs) = (&self.binned_x, &self.binned_y, &self.binned_z, &self.binned_r, &self.binned_slot);
        let scan = |cells: Range<usize>, found_lo: &mut Vec<u32>, found_hi: &mut Vec<u32>| -> usize {
            let mut used = 0usize;
            for c in cells {
                let (cx, cy, cz) = (c % dx, (c / dx) % dy, c / (dx * dy));
                let (own_start, own_end) = (start[c] as usize, start[c + 1] as usize);
                if own_start == own_end {
                    continue;
                }
                let (ranges, count) = forward_ranges(cx, cy, cz);
                let forward: usize = ranges[..count].iter().map(|r| r.1 - r.0).sum();
                for q in own_start..own_end {
                    let room = used + (own_end - q - 1) + forward;
                    if found_lo.len() < room {
                        let grown = room.max(2 * found_lo.len()).max(1024);
                        found_lo.resize(grown, 0);
                        found_hi.resize(grown, 0);
                    }
                    let (lo_out, hi_out) = (&mut found_lo[..], &mut found_hi[..]);
                    let xa = [bx[q], by[q], bz[q]];
                    let ra = br[q] + margin;
                    let a = bs[q];
                    for &(lo, hi) in core::iter::once(&(q + 1, own_end)).chain(&ranges[..count]) {
                        let candidates = bx[lo..hi].iter().zip(&by[lo..hi]).zip(&bz[lo..hi]).zip(&br[lo..hi]).zip(&bs[lo..hi]);
                        for ((((&x, &y), &z), &r), &b) in candidates {
                            let d = [xa[0] - x, xa[1] - y, xa[2] - z];
                            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                            let reach = ra + r;
                            // Branch-free compaction: the test is unpredictable, the store is not.
                            lo_out[used] = a.min(b);
                            hi_out[used] = a.max(b);
                            used += (d2 < reach * reach) as usize;
                        }
                    }
                }
            }
            used
        };
        let members = team.map_or(1, Team::threads);
        self.found.resize_with(members, Default::default);
        // Member t scans the cells from the first holding sphere ⌊t n / members⌋ of the
        // binned order.
        let cut = |t: usize| if t == members { cells } else { start[..cells].partition_point(|&q| (q as usize) < n * t / members) };
        let found = Disjoint::new(&mut self.found[..]);
        let part = |t: usize| {
            // SAFETY: each member takes its own entry.
            let (lo, hi, used) = &mut unsafe { found.range(t..t + 1) }[0];
            *used = scan(cut(t)..cut(t + 1), lo, hi);
        };
        match team {
            Some(team) => team.broadcast(&part),
            None => part(0),
        }
        let found = &self.found[..members];
        // Counting sort by the lower slot, then each slot's partners by slot: the list comes
        // out sorted by (first, second) without a global sort.
        self.first_start.clear();
        self.first_start.resize(n + 1, 0);
        for (lo, _, used) in found {
            for &a in &lo[..*used] {
                self.first_start[a as usize + 1] += 1;
            }
        }
        for k in 0..n {
            self.first_start[k + 1] += self.first_start[k];
        }
        self.partners.resize(found.iter().map(|f| f.2).sum(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.first_start[..n]);
        for (lo, hi, used) in found {
            for (&a, &b) in lo[..*used].iter().zip(&hi[..*used]) {
                let slot = &mut self.fill[a as usize];
                self.partners[*slot as usize] = b;
                *slot += 1;
            }
        }
        let total = self.partners.len();
        first.resize(total, 0);
        second.resize(total, 0);
        keys.resize(total, 0);
        // Each slot's partners sorted, the list written: by ranges of slots per member.
        let first_start = &self.first_start;
        let (partners, first, second, keys) = (Disjoint::new(&mut self.partners[..]), Disjoint::new(&mut first[..]), Disjoint::new(&mut second[..]), Disjoint::new(&mut keys[..]));
        let write = |t: usize| {
            let slots = (n * t / members)..(n * (t + 1) / members);
            let entries = first_start[slots.start] as usize..first_start[slots.end] as usize;
            // SAFETY: the members' slot ranges are disjoint, so are their entry ranges.
            let (partners, first, second, keys) = unsafe { (partners.range(entries.clone()), first.range(entries.clone()), second.range(entries.clone()), keys.range(entries.clone())) };
            for a in slots {
                let range = first_start[a] as usize - entries.start..first_start[a + 1] as usize - entries.start;
                let partners = &mut partners[range.clone()];
                partners.sort_unstable();
                for ((&b, f), (s2, key)) in partners.iter().zip(&mut first[range.clone()]).zip(second[range.clone()].iter_mut().zip(&mut keys[range])) {
                    *f = a as u32;
                    *s2 = b;
                    *key = contact_key(a as u32, b);
                }
            }
        };
        match team {
            Some(team) => team.broadcast(&write),
            None => write(0),
        }
    }
}

/// Carries tangential springs from an old sorted key list to a new one: a persisting
/// contact keeps its spring, a new contact starts at zero, an ended one is dropped.
/// A merge of two sorted lists, O(old + new).
pub fn transfer_springs(old_keys: &[u64], old_springs: &[Vec3], new_keys: &[u64], new_springs: &mut Vec<Vec3>) {
    new_springs.clear();
    let mut k = 0;
    for &key in new_keys {
        while k < old_keys.len() && old_keys[k] < key {
            k += 1;
        }
        if k < old_keys.len() && old_keys[k] == key {
            new_springs.push(old_springs[k]);
        } else {
            new_springs.push([0.0; 3]);
        }
    }
}

/// Contacts (pairs or particle–wall) with their sorted keys and tangential springs, and
/// the buffers the next list is built in.
#[derive(Clone, Debug, Default)]
pub struct ContactList {
    /// First slot of each entry (a particle slot).
    pub first: Vec<u32>,
    /// Second slot (a particle slot for pairs, a wall index for wall contacts).
    pub second: Vec<u32>,
    /// Sorted keys.
    pub keys: Vec<u64>,
    /// Tangential spring `ξ` of each entry, m, in the entry's orientation.
    pub springs: Vec<Vec3>,
    /// The list being built.
    pub next_first: Vec<u32>,
    /// The list being built.
    pub next_second: Vec<u32>,
    /// The list being built.
    pub next_keys: Vec<u64>,
    next_springs: Vec<Vec3>,
    remap: Vec<(u64, Vec3)>,
}

impl ContactList {
    /// Installs the list built in `next_*`, carrying springs over by key.
    pub fn commit(&mut self) {
        transfer_springs(&self.keys, &self.springs, &self.next_keys, &mut self.next_springs);
        std::mem::swap(&mut self.first, &mut self.next_first);
        std::mem::swap(&mut self.second, &mut self.next_second);
        std::mem::swap(&mut self.keys, &mut self.next_keys);
        std::mem::swap(&mut self.springs, &mut self.next_springs);
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// After particles moved from slot `old` to slot `new_slot[old]`, rewrites the pair
    /// list in the new slots: each pair is re-oriented `first < second` (its spring negated
    /// if that swapped the two, which negates its force exactly) and the list re-sorted by
    /// key. Entries with a zero spring are dropped: a new list starts them at zero anyway.
    pub fn remap_pairs(&mut self, new_slot: &[u32]) {
        self.remap.clear();
        for k in 0..self.keys.len() {
            let xi = self.springs[k];
            if xi == [0.0; 3] {
                continue;
            }
            let (a, b) = (new_slot[self.first[k] as usize], new_slot[self.second[k] as usize]);
            let (key, xi) = if a < b { (contact_key(a, b), xi) } else { (contact_key(b, a), [-xi[0], -xi[1], -xi[2]]) };
            self.remap.push((key, xi));
        }
        self.remap.sort_unstable_by_key(|&(key, _)| key);
        self.first.clear();
        self.second.clear();
        self.keys.clear();
        self.springs.clear();
        for &(key, xi) in &self.remap {
            self.first.push((key >> 32) as u32);
            self.second.push(key as u32);
            self.keys.push(key);
            self.springs.push(xi);
        }
    }
}

/// The particle–wall candidates: every (particle, wall) whose surface is closer to the
/// particle's centre than its radius plus `margin`, in the next columns of `list` ordered by
/// (particle id, wall) (`order` is scratch), then committed with their springs carried
/// over by key. The same skin as the pairs': a candidate not listed cannot touch before the
/// particle has moved `margin` (the distance to a fixed set is 1-Lipschitz).
pub fn find_wall_candidates(p: &Particles, walls: &[WallBody], margin: f64, order: &mut Vec<(u64, u32, u32)>, list: &mut ContactList) {
    order.clear();
    for (w, wall) in walls.iter().enumerate() {
        for k in 0..p.len() {
            if let Some(sp) = wall.shape.surface(p.position(k)) {
                if sp.overlap(p.radius[k] + margin) > 0.0 {
                    order.push((contact_key(p.id[k], w as u32), k as u32, w as u32));
                }
            }
        }
    }
    order.sort_unstable_by_key(|&(key, _, _)| key);
    list.next_first.clear();
    list.next_second.clear();
    list.next_keys.clear();
    for &(key, k, w) in order.iter() {
        list.next_keys.push(key);
        list.next_first.push(k);
        list.next_second.push(w);
    }
    list.commit();
}

/// For each particle slot, its pair-list entries in ascending order of partner slot:
/// entry `e` is pair `e >> 1`, with the particle first (`e & 1 == 0`) or second.
///
/// The list is sorted by `(first, second)` with `first < second`, so scattering its entries
/// in list order gives each slot its partners in ascending order without a sort: first the
/// pairs `(a, k)`, `a < k`, by `a`, then the pairs `(k, b)` by `b`.
#[derive(Clone, Debug, Default)]
pub struct Csr {
    /// `entries[offsets[k]..offsets[k + 1]]` belong to slot `k`.
    pub offsets: Vec<u32>,
    /// Encoded pair entries.
    pub entries: Vec<u32>,
    cursor: Vec<u32>,
}

impl Csr {
    /// Builds the index of the sorted pair list `(first, second)` over `n` slots.
    pub fn build(&mut self, n: usize, first: &[u32], second: &[u32]) {
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for (&a, &b) in first.iter().zip(second) {
            self.offsets[a as usize + 1] += 1;
            self.offsets[b as usize + 1] += 1;
        }
        for k in 0..n {
            self.offsets[k + 1] += self.offsets[k];
        }
        self.entries.clear();
        self.entries.resize(self.offsets[n] as usize, 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.offsets[..n]);
        for (p, (&a, &b)) in first.iter().zip(second).enumerate() {
            let entry = (p as u32) << 1;
            let (a, b) = (a as usize, b as usize);
            self.entries[self.cursor[a] as usize] = entry;
            self.cursor[a] += 1;
            self.entries[self.cursor[b] as usize] = entry | 1;
            self.cursor[b] += 1;
        }
    }
}

