//! Close pairs of ball centres, found with the project's neighbour search
//! ([`crate::neighbour::CellSearch`]), for the placement, the separation and the measurements.

use crate::neighbour::{CellSearch, Spheres};

/// Pairs `(i, j)`, `i < j`, of `positions` with centres closer than `reach`,
/// `(p_i − p_j)_x² + (p_i − p_j)_y² + (p_i − p_j)_z² < reach²` (summed in that order), in
/// ascending order; `search` holds the search's buffers between calls.
///
/// The search lists the pairs of spheres of radius `reach/2` within a margin of `1e-6 reach`,
/// a superset of the pairs closer than `reach` whatever the rounding of its own reach test;
/// the test above then keeps exactly the pairs closer than `reach`, and the search's order,
/// ascending `(i, j)`, is the order of the list.
pub(super) fn close_pairs(search: &mut CellSearch, positions: &[[f64; 3]], reach: f64) -> Vec<(u32, u32)> {
    let n = positions.len();
    let column = |d: usize| -> Vec<f64> { positions.iter().map(|p| p[d]).collect() };
    let (x, y, z) = (column(0), column(1), column(2));
    let radius = vec![0.5 * reach; n];
    let id: Vec<u32> = (0..n as u32).collect();
    let spheres = Spheres { x: &x, y: &y, z: &z, radius: &radius, id: &id };
    let (mut first, mut second, mut keys) = (Vec::new(), Vec::new(), Vec::new());
    search.find(spheres, 1e-6 * reach, &mut first, &mut second, &mut keys);
    let reach2 = reach * reach;
    first
        .into_iter()
        .zip(second)
        .filter(|&(i, j)| {
            let (p, q) = (positions[i as usize], positions[j as usize]);
            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2) < reach2
        })
        .collect()
}
