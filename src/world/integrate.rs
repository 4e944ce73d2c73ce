//! Integration, the velocity-Verlet stage of a step (docs/model.md, "Equations of motion"):
//! the half kicks and the drift over the owned particles, with the travels the horizons
//! need, gravity's work and the largest speeds the skin criterion books.

use std::ops::Range;

use granula_kernels::integrate::{kick_drift_travel, kicks};
use granula_kernels::particles::Particles;
use granula_kernels::vec3::Vec3;

use super::{run, CHUNK};
use crate::team::{share, Disjoint, Team};

/// What the first half of a step found: the largest speed and the largest speed in the
/// list's frame (each times `Δt`: the skin they used up) and gravity's work.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Drift {
    /// `max_k |v_k| Δt`, m.
    pub(crate) moved: f64,
    /// `max_k |v_k − V| Δt` with `V` the list's frame, m.
    pub(crate) moved_in_frame: f64,
    /// `Σ m g·Δx` of the drift, J.
    pub(crate) gravity_work: f64,
}

/// The integration stage and its scratch: per-chunk sums and per-member maxima, so that no
/// bit depends on the thread count.
#[derive(Clone, Debug, Default)]
pub(crate) struct Integration {
    /// Per chunk of [`CHUNK`] particles: the gravity work of its particles.
    chunk_sums: Vec<f64>,
    /// Largest squared speed in each member's share of the particles, absolute and in the
    /// list's frame.
    member_max: Vec<[f64; 2]>,
}

/// The columns the first half of a step moves besides the particles': the travels and the
/// frame velocities of the contact horizons.
pub(crate) struct TravelColumns<'a> {
    /// Travel of each slot since the last build, m (advanced by the drift).
    pub(crate) travel: &'a mut [f64],
    /// Frame velocity of each slot, m/s, three columns.
    pub(crate) frames: [&'a [f64]; 3],
    /// The list's frame velocity `V`, m/s.
    pub(crate) list_frame: Vec3,
}

impl Integration {
    /// The first half of a step over the `owned` slots: the half kick with the last forces
    /// (after the step before's second one, in the same pass, when `pending_kick`), the
    /// drift and the travels.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn first_half(&mut self, p: &mut Particles, owned: Range<usize>, columns: TravelColumns<'_>, g: Vec3, dt: f64, pending_kick: bool, team: Option<&Team>) -> Drift {
        let members = team.map_or(1, Team::threads);
        let n = owned.len();
        let chunks = n.div_ceil(CHUNK);
        self.chunk_sums.clear();
        self.chunk_sums.resize(chunks, 0.0);
        self.member_max.clear();
        self.member_max.resize(members, [0.0; 2]);
        {
            let Particles { x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, mass, inv_mass, inv_inertia, .. } = p;
            let columns_mut = [x, y, z, vx, vy, vz, wx, wy, wz].map(|c| Disjoint::new(&mut c[owned.clone()]));
            let travel = Disjoint::new(&mut columns.travel[owned.clone()]);
            let frames = columns.frames.map(|c| &c[owned.clone()]);
            let gravity_work = Disjoint::new(&mut self.chunk_sums);
            let max_v2 = Disjoint::new(&mut self.member_max);
            let frame_v = columns.list_frame;
            let f = [&fx[owned.clone()], &fy[owned.clone()], &fz[owned.clone()]];
            let torque = [&tx[owned.clone()], &ty[owned.clone()], &tz[owned.clone()]];
            let (mass, inv_mass, inv_inertia) = (&mass[owned.clone()], &inv_mass[owned.clone()], &inv_inertia[owned.clone()]);
            run(team, &|t| {
                let r = share(n, members, t, CHUNK);
                // SAFETY (every `range` below): the members' shares are disjoint.
                let [x, y, z, vx, vy, vz, wx, wy, wz] = columns_mut.each_ref().map(|c| unsafe { c.range(r.clone()) });
                let (force, torque) = (f.map(|c| &c[r.clone()]), torque.map(|c| &c[r.clone()]));
                let travel = unsafe { travel.range(r.clone()) };
                let (inv_mass, inv_inertia) = (&inv_mass[r.clone()], &inv_inertia[r.clone()]);
                let frame = frames.map(|c| &c[r.clone()]);
                // With the largest |v|² and |v − V|² (V the list's frame) of the drift.
                let v2 = kick_drift_travel([x, y, z], [&mut *vx, &mut *vy, &mut *vz], [wx, wy, wz], force, torque, inv_mass, inv_inertia, travel, g, frame, frame_v, dt, pending_kick);
                if g != [0.0; 3] {
                    // Σ m g·Δx with Δx = v Δt, the drift above, per chunk.
                    let sums = unsafe { gravity_work.range(r.start / CHUNK..r.end.div_ceil(CHUNK)) };
                    for (c, sum) in sums.iter_mut().enumerate() {
                        let lo = c * CHUNK;
                        let hi = (lo + CHUNK).min(r.len());
                        *sum = (lo..hi).map(|k| mass[r.start + k] * (g[0] * vx[k] + g[1] * vy[k] + g[2] * vz[k])).fold(0.0, |a, b| a + b);
                    }
                }
                let slot = unsafe { max_v2.range(t..t + 1) };
                slot[0] = v2;
            });
        }
        let gravity_work = if g != [0.0; 3] { self.chunk_sums.iter().fold(0.0, |a, b| a + b) * dt } else { 0.0 };
        let [v2, u2] = self.member_max.iter().fold([0.0f64; 2], |[a, b], &[c, d]| [a.max(c), b.max(d)]);
        Drift { moved: v2.sqrt() * dt, moved_in_frame: u2.sqrt() * dt, gravity_work }
    }

    /// The second half kick of a step over the `owned` slots, with the forces just computed.
    pub(crate) fn second_half_kick(p: &mut Particles, owned: Range<usize>, g: Vec3, dt: f64, team: Option<&Team>) {
        let h = 0.5 * dt;
        let members = team.map_or(1, Team::threads);
        let n = owned.len();
        let Particles { vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, inv_mass, inv_inertia, .. } = p;
        let columns = [vx, vy, vz, wx, wy, wz].map(|c| Disjoint::new(&mut c[owned.clone()]));
        let f = [&fx[owned.clone()], &fy[owned.clone()], &fz[owned.clone()]];
        let torque = [&tx[owned.clone()], &ty[owned.clone()], &tz[owned.clone()]];
        let (inv_mass, inv_inertia) = (&inv_mass[owned.clone()], &inv_inertia[owned.clone()]);
        run(team, &|t| {
            let r = share(n, members, t, CHUNK);
            // SAFETY: the members' shares are disjoint.
            let [vx, vy, vz, wx, wy, wz] = columns.each_ref().map(|c| unsafe { c.range(r.clone()) });
            let (force, torque) = (f.map(|c| &c[r.clone()]), torque.map(|c| &c[r.clone()]));
            kicks([vx, vy, vz], [wx, wy, wz], force, torque, &inv_mass[r.clone()], &inv_inertia[r.clone()], g, h);
        });
    }
}
