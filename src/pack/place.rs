//! The placement: random sequential addition of the loose cloud (module docs of [`super`],
//! step 1).

use super::pairs::close_pairs;
use super::{PackError, PackOptions, PackPhase, PackProgress, MAX_PLACEMENT_TRIES_PER_BALL, PLACEMENT_GAP};
use crate::neighbour::CellSearch;
use crate::scene::packing::{rng, uniform};

/// Random sequential addition of `count` balls in the container below the initial height:
/// random positions, drawn one after the other, each kept if it is in the container and at
/// least `2 R + gap` from every ball kept before it. Returns the balls and the positions
/// tried.
///
/// The positions are drawn in batches, and the conflicts of a batch found at once by the
/// neighbour search among the balls kept so far and the batch ([`close_pairs`]); then the
/// batch's positions are decided in the order they were drawn, each against the balls kept
/// before it (those of earlier batches and the ones of its own batch already kept). That is
/// the sequential addition exactly: the same balls, tries and progress reports whatever the
/// batches.
pub(super) fn place(o: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<(Vec<[f64; 3]>, u64), PackError> {
    let r = o.radius;
    let gap = PLACEMENT_GAP * r;
    let rho_max = o.container_radius - r - gap;
    let (z_lo, z_hi) = (r + gap, (o.initial_height() - r).max(r + gap));
    let reach = 2.0 * r + gap;
    let mut g = rng(o.seed);
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(o.count);
    let budget = (o.count as u64).saturating_mul(MAX_PLACEMENT_TRIES_PER_BALL as u64);
    let mut tries = 0u64;
    let report_every = (o.count / 100).max(1);
    let mut search = CellSearch::default();
    // Tries per ball kept in the last batch, which sizes the next.
    let mut tries_per_ball = 1.0f64;
    // Each try of the batch: its position, `None` outside the container; the balls
    // considered by the search: those kept, then the batch's positions in the container.
    let mut batch: Vec<Option<[f64; 3]>> = Vec::new();
    let mut points: Vec<[f64; 3]> = Vec::new();
    while out.len() < o.count {
        if tries >= budget {
            return Err(PackError::Placement { placed: out.len(), count: o.count, fraction: o.initial_fraction });
        }
        let missing = (o.count - out.len()) as f64;
        let size = (missing * tries_per_ball).ceil().clamp(64.0, (4 * o.count).max(1 << 16) as f64) as u64;
        let size = size.min(budget - tries) as usize;
        batch.clear();
        points.clear();
        points.extend_from_slice(&out);
        for _ in 0..size {
            // Uniform in the disc by rejection from its square (no trigonometry: exact and
            // platform-independent).
            let x = (2.0 * uniform(&mut g) - 1.0) * rho_max;
            let y = (2.0 * uniform(&mut g) - 1.0) * rho_max;
            let z = z_lo + uniform(&mut g) * (z_hi - z_lo);
            if x * x + y * y > rho_max * rho_max {
                batch.push(None);
            } else {
                batch.push(Some([x, y, z]));
                points.push([x, y, z]);
            }
        }
        // Point k of the batch (index `kept + k` of `points`) conflicts with the points
        // `earlier[start[k]..start[k + 1]]` before it; pairs of kept balls are never closer
        // than `reach`.
        let kept = out.len();
        let in_batch = points.len() - kept;
        let pairs = close_pairs(&mut search, &points, reach);
        let mut start = vec![0usize; in_batch + 1];
        for &(_, b) in &pairs {
            start[b as usize - kept + 1] += 1;
        }
        for k in 0..in_batch {
            start[k + 1] += start[k];
        }
        let mut earlier = vec![0u32; pairs.len()];
        let mut fill = start.clone();
        for &(a, b) in &pairs {
            let k = b as usize - kept;
            earlier[fill[k]] = a;
            fill[k] += 1;
        }
        // Whether each point of `points` is a ball (those kept, and the batch's once kept).
        let mut ball = vec![true; kept];
        ball.resize(points.len(), false);
        let (tries_before, kept_before) = (tries, out.len());
        let mut k = 0;
        for position in &batch {
            tries += 1;
            let Some(c) = *position else { continue };
            let free = earlier[start[k]..start[k + 1]].iter().all(|&a| !ball[a as usize]);
            ball[kept + k] = free;
            k += 1;
            if !free {
                continue;
            }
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
            if out.len() == o.count {
                break;
            }
        }
        let kept_now = (out.len() - kept_before) as f64;
        // None kept: more than the batch's tries per ball.
        tries_per_ball = if kept_now > 0.0 { (tries - tries_before) as f64 / kept_now } else { 2.0 * (tries - tries_before) as f64 };
    }
    Ok((out, tries))
}
