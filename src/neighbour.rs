//! Contact detection and the tangential-spring table.
//!
//! The reference search is a uniform-grid cell search redone every step: it finds every pair
//! with `|x_i − x_j| < R_i + R_j + margin`. Pairs are oriented so that the lower stable id
//! comes first and sorted by `(id_i, id_j)`; a pair's force is then computed the same way
//! whatever the storage order, and the forces on a particle are summed in ascending order
//! of partner id, so the trajectory does not depend on how the list was built.

use granula_kernels::particles::Particles;
use granula_kernels::vec3::Vec3;

use crate::scene::{Scene, SceneError, MAX_INITIAL_OVERLAP};

/// Key of a contact between stable ids `a < b` (pairs) or of particle `a` with wall `b`.
#[inline]
pub fn contact_key(a: u32, b: u32) -> u64 {
    ((a as u64) << 32) | b as u64
}

/// Reusable buffers of the cell search (no allocation once they have grown).
#[derive(Debug, Default, Clone)]
pub struct CellSearch {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    fill: Vec<u32>,
    found: Vec<(u64, u32, u32)>,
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

impl CellSearch {
    /// All pairs of slots `(a, b)` with `|x_a − x_b| < R_a + R_b + margin`, written to
    /// `pair_i`, `pair_j` and their keys to `keys`, oriented `id[a] < id[b]` and sorted by key.
    pub fn find(&mut self, s: Spheres<'_>, margin: f64, pair_i: &mut Vec<u32>, pair_j: &mut Vec<u32>, keys: &mut Vec<u64>) {
        pair_i.clear();
        pair_j.clear();
        keys.clear();
        self.found.clear();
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
        // Cells at least as wide as the largest possible contact distance, so that every
        // partner is in the 27 cells around a sphere's own.
        let mut h = 2.0 * r_max + margin;
        let dims = |h: f64| -> [usize; 3] { core::array::from_fn(|d| ((hi[d] - lo[d]) / h).floor() as usize + 1) };
        let mut dim = dims(h);
        while dim.iter().map(|&d| d as f64).product::<f64>() > (CELLS_PER_SPHERE * n) as f64 {
            h *= 2.0;
            dim = dims(h);
        }
        let cells = dim[0] * dim[1] * dim[2];
        let cell3 = |k: usize| -> [usize; 3] {
            let c = [s.x[k], s.y[k], s.z[k]];
            core::array::from_fn(|d| (((c[d] - lo[d]) / h) as usize).min(dim[d] - 1))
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
        self.sorted.clear();
        self.sorted.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start);
        for k in 0..n {
            let c = self.cell_of[k] as usize;
            self.sorted[self.fill[c] as usize] = k as u32;
            self.fill[c] += 1;
        }
        for a in 0..n {
            let ca = cell3(a);
            let xa = [s.x[a], s.y[a], s.z[a]];
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let c = [ca[0] as i64 + dx, ca[1] as i64 + dy, ca[2] as i64 + dz];
                        if (0..3).any(|d| c[d] < 0 || c[d] >= dim[d] as i64) {
                            continue;
                        }
                        let idx = ((c[2] as usize * dim[1]) + c[1] as usize) * dim[0] + c[0] as usize;
                        let range = self.cell_start[idx] as usize..self.cell_start[idx + 1] as usize;
                        for &b in &self.sorted[range] {
                            let b = b as usize;
                            if s.id[b] <= s.id[a] {
                                continue;
                            }
                            let r = [xa[0] - s.x[b], xa[1] - s.y[b], xa[2] - s.z[b]];
                            let d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                            let reach = s.radius[a] + s.radius[b] + margin;
                            if d2 < reach * reach {
                                self.found.push((contact_key(s.id[a], s.id[b]), a as u32, b as u32));
                            }
                        }
                    }
                }
            }
        }
        self.found.sort_unstable_by_key(|&(key, _, _)| key);
        for &(key, a, b) in &self.found {
            keys.push(key);
            pair_i.push(a);
            pair_j.push(b);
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

/// Rejects a scene whose particles overlap each other (or coincide) by more than
/// [`MAX_INITIAL_OVERLAP`] of the smaller radius, or overlap a wall likewise.
pub fn check_initial_overlaps(scene: &Scene) -> Result<(), SceneError> {
    let n = scene.particles.len();
    let col = |d: usize| -> Vec<f64> { scene.particles.iter().map(|p| p.position[d]).collect() };
    let (x, y, z) = (col(0), col(1), col(2));
    let radius: Vec<f64> = scene.particles.iter().map(|p| p.radius).collect();
    let id: Vec<u32> = (0..n as u32).collect();
    let spheres = Spheres { x: &x, y: &y, z: &z, radius: &radius, id: &id };
    let (mut pi, mut pj, mut keys) = (Vec::new(), Vec::new(), Vec::new());
    CellSearch::default().find(spheres, 0.0, &mut pi, &mut pj, &mut keys);
    for (&a, &b) in pi.iter().zip(&pj) {
        let (a, b) = (a as usize, b as usize);
        let r = [x[a] - x[b], y[a] - y[b], z[a] - z[b]];
        let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let r_min = radius[a].min(radius[b]);
        if d == 0.0 {
            return Err(SceneError {
                file: None,
                line: None,
                field: format!("particle[{b}].position"),
                message: format!("particle[{b}] has the same centre as particle[{a}]; move one of them"),
            });
        }
        let overlap = radius[a] + radius[b] - d;
        if overlap > MAX_INITIAL_OVERLAP * r_min {
            return Err(SceneError {
                file: None,
                line: None,
                field: format!("particle[{b}].position"),
                message: format!(
                    "particle[{b}] overlaps particle[{a}] by {:.3} % of the smaller radius (at most {} % allowed): \
                     centres {d:e} m apart, radii {:e} and {:e} m; move them apart",
                    100.0 * overlap / r_min,
                    100.0 * MAX_INITIAL_OVERLAP,
                    radius[a],
                    radius[b]
                ),
            });
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        let shape = crate::walls::shape(&wall.kind);
        for (k, p) in scene.particles.iter().enumerate() {
            use granula_kernels::walls::WallShape;
            let Some(sp) = shape.surface(p.position) else { continue };
            let overlap = sp.overlap(p.radius);
            if overlap > MAX_INITIAL_OVERLAP * p.radius {
                return Err(SceneError {
                    file: None,
                    line: None,
                    field: format!("particle[{k}].position"),
                    message: format!(
                        "particle[{k}] overlaps wall[{w}] \"{}\" by {:.3} % of its radius (at most {} % allowed){}",
                        wall.name,
                        100.0 * overlap / p.radius,
                        100.0 * MAX_INITIAL_OVERLAP,
                        if sp.distance <= 0.0 { "; its centre is on the wrong side of the wall" } else { "" }
                    ),
                });
            }
        }
    }
    Ok(())
}
