//! The placement: random sequential addition of the loose cloud (module docs of [`super`],
//! step 1).

use super::grid::Grid;
use super::{PackError, PackOptions, PackPhase, PackProgress, MAX_PLACEMENT_TRIES_PER_BALL, PLACEMENT_GAP};
use crate::packing::{rng, uniform};

/// Random sequential addition of `count` balls in the container below the initial height.
pub(super) fn place(o: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<(Vec<[f64; 3]>, u64), PackError> {
    let r = o.radius;
    let gap = PLACEMENT_GAP * r;
    let rho_max = o.container_radius - r - gap;
    let (z_lo, z_hi) = (r + gap, (o.initial_height() - r).max(r + gap));
    let d_min2 = (2.0 * r + gap) * (2.0 * r + gap);
    // Cells at least one minimum distance wide: a conflict is in the 27 cells around.
    let mut grid = Grid::new([-rho_max, -rho_max, z_lo], [rho_max, rho_max, z_hi], 2.0 * r + gap);
    let mut g = rng(o.seed);
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(o.count);
    let budget = (o.count as u64).saturating_mul(MAX_PLACEMENT_TRIES_PER_BALL as u64);
    let mut tries = 0u64;
    let report_every = (o.count / 100).max(1);
    while out.len() < o.count {
        if tries >= budget {
            return Err(PackError::Placement { placed: out.len(), count: o.count, fraction: o.initial_fraction });
        }
        tries += 1;
        // Uniform in the disc by rejection from its square (no trigonometry: exact and
        // platform-independent).
        let x = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let y = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let z = z_lo + uniform(&mut g) * (z_hi - z_lo);
        if x * x + y * y > rho_max * rho_max {
            continue;
        }
        let c = [x, y, z];
        if grid.any_within(c, d_min2, &out) {
            continue;
        }
        grid.insert(c, out.len() as u32);
        out.push(c);
        if out.len().is_multiple_of(report_every) || out.len() == o.count {
            progress(PackProgress {
                phase: PackPhase::Placement,
                done: out.len() as u64,
                total: o.count as u64,
                time: 0.0,
                residual: 0.0,
                target: 0.0,
                finished: out.len() == o.count,
            });
        }
    }
    Ok((out, tries))
}
