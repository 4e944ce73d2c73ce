//! The separation: Gauss–Seidel removal of the soft contacts' overlaps before a settling
//! at a higher stiffness (module docs of [`super`], step 4).

use std::time::Instant;

use super::job::{Paused, PhaseEnd, State};
use super::pairs::close_pairs;
use super::{PackControl, PackError, PackOptions, PackPhase, PackProgress, PhaseReport, MAX_SEPARATION_SWEEPS};
use crate::neighbour::CellSearch;

/// The loop state of a separation between sweeps.
pub(super) struct Sweeps {
    pub(super) pairs: Vec<(u32, u32)>,
    pub(super) moved: Vec<f64>,
    pub(super) rebuild: bool,
    pub(super) sweeps: u64,
}

/// Removes the overlaps geometrically ([`crate::pack`] docs, step 4) and sets the velocities
/// to zero.
///
/// Each sweep moves the two balls of every overlapping pair apart along their line of
/// centres by half the overlap each, in ascending pair order (Gauss–Seidel: later pairs see
/// the moved balls), then pushes balls out of the floor and the cylinder, until the largest
/// overlap found in a sweep is at most [`PackOptions::separation_tolerance`]` · R`.
///
/// `resumed`: the sweeps' bookkeeping where a checkpoint left them (and the phase's
/// wall-clock seconds before). The phase stops early, returning [`PhaseEnd::Paused`], after a
/// sweep during which `control`'s interrupt was raised.
pub(super) fn separate(
    o: &PackOptions,
    stage: u8,
    state: &mut State,
    resumed: Option<Sweeps>,
    seconds_before: f64,
    control: &PackControl<'_>,
    progress: &mut dyn FnMut(PackProgress),
) -> Result<PhaseEnd, PackError> {
    let t0 = Instant::now();
    let phase = PackPhase::Separation(stage);
    let positions = &mut state.position[..];
    state.velocity.iter_mut().for_each(|v| *v = [0.0; 3]);
    state.spin.iter_mut().for_each(|v| *v = [0.0; 3]);
    let r = o.radius;
    let rc = o.container_radius;
    let tolerance = o.separation_tolerance * r;
    let n = positions.len();
    // Pairs closer than 2R + margin; rebuilt once a ball may have moved margin/2, so that no
    // unlisted pair can overlap (the skin argument of the world's Verlet list).
    let margin = 0.05 * r;
    let mut search = CellSearch::default();
    let Sweeps { mut pairs, mut moved, mut rebuild, mut sweeps } =
        resumed.unwrap_or_else(|| Sweeps { pairs: Vec::new(), moved: vec![0.0f64; n], rebuild: true, sweeps: 0 });
    loop {
        if rebuild {
            pairs = close_pairs(&mut search, positions, 2.0 * r + margin);
            moved.iter_mut().for_each(|m| *m = 0.0);
            rebuild = false;
        }
        let mut worst = 0.0f64;
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (positions[i], positions[j]);
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let overlap = 2.0 * r - dist;
            if overlap > 0.0 {
                worst = worst.max(overlap);
                let s = 0.5 * overlap / dist;
                for c in 0..3 {
                    positions[i][c] += s * d[c];
                    positions[j][c] -= s * d[c];
                }
                moved[i] += 0.5 * overlap;
                moved[j] += 0.5 * overlap;
            }
        }
        for (k, p) in positions.iter_mut().enumerate() {
            let floor = r - p[2];
            if floor > 0.0 {
                worst = worst.max(floor);
                p[2] += floor;
                moved[k] += floor;
            }
            let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let wall = rho + r - rc;
            if wall > 0.0 {
                worst = worst.max(wall);
                p[0] -= wall * p[0] / rho;
                p[1] -= wall * p[1] / rho;
                moved[k] += wall;
            }
        }
        if moved.iter().any(|&m| m > 0.5 * margin) {
            rebuild = true;
        }
        let finished = worst <= tolerance;
        if finished || sweeps % 100 == 0 {
            progress(PackProgress {
                phase,
                done: sweeps,
                total: MAX_SEPARATION_SWEEPS,
                time: 0.0,
                residual: worst,
                target: tolerance,
                finished,
            });
        }
        if finished {
            return Ok(PhaseEnd::Done(PhaseReport {
                phase,
                youngs_modulus: 0.0,
                friction: 0.0,
                restitution: 0.0,
                steps: sweeps,
                dt: 0.0,
                simulated_time: 0.0,
                seconds: seconds_before + t0.elapsed().as_secs_f64(),
                residual: worst,
                target: tolerance,
                max_unbalanced_force: f64::NAN,
                max_speed: 0.0,
            }));
        }
        if sweeps >= MAX_SEPARATION_SWEEPS {
            return Err(PackError::Separation { overlap: worst, tolerance, sweeps });
        }
        sweeps += 1;
        if control.interrupted() {
            let seconds = seconds_before + t0.elapsed().as_secs_f64();
            return Ok(PhaseEnd::Paused(Paused::Separation(Sweeps { pairs, moved, rebuild, sweeps }), seconds, true));
        }
    }
}
