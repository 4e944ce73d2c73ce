//! Where the contact pass reads the spheres: the step's [`Records`], or the particle columns
//! themselves ([`Spheres`]). Both give the kernel the same values, hence the same bits.

use super::lanes::{per_lane, Lanes, Near, Quad};
use super::Records;
use crate::particles::Particles;

/// The spheres a contact stage reads (positions, radii, velocities, masses, angular velocities
/// and materials), in one of two layouts with the same values:
/// * [`Spheres::Records`]: the records loaded for this step ([`Records::load`]). Four
///   particles' quantities are then four aligned loads and a transpose, one cache line per
///   particle and quantity: the faster read when most particles have candidates to evaluate,
///   worth the loading pass over every particle.
/// * [`Spheres::Columns`]: the structure-of-arrays columns of [`Particles`], read lane by
///   lane (a cache line per column). No loading pass: the cheaper choice when few particles
///   have candidates to evaluate, for example a packing that has broken up.
#[derive(Clone, Copy, Debug)]
pub enum Spheres<'a> {
    /// Records loaded from the particles after their last change.
    Records(&'a Records),
    /// The particles' columns.
    Columns(&'a Particles),
}

impl<'a> From<&'a Records> for Spheres<'a> {
    fn from(records: &'a Records) -> Self {
        Spheres::Records(records)
    }
}

impl<'a> From<&'a Particles> for Spheres<'a> {
    fn from(particles: &'a Particles) -> Self {
        Spheres::Columns(particles)
    }
}

/// One quantity of four `f64` per sphere, as the kernel reads it.
#[derive(Clone, Copy)]
pub(super) enum Quantity {
    /// `[x, y, z, R]`.
    Position,
    /// `[v_x, v_y, v_z, m]`.
    Velocity,
    /// `[ω_x, ω_y, ω_z, 0]`.
    Spin,
}

/// The reads of the contact pass, for either layout of [`Spheres`].
pub(super) trait Source: Sync {
    /// Number of slots that every read below may index.
    fn slots(&self) -> usize;

    /// The four columns of `quantity` for the slots `idx[l]`.
    ///
    /// # Safety
    /// Every `idx[l] < self.slots()`.
    unsafe fn columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, idx: &[u32; N]) -> [V; 4];

    /// Whether [`Source::near_columns`] reads a run of slots faster than [`Source::columns`]
    /// reads them lane by lane.
    const NEAR_RUNS: bool;

    /// [`Source::columns`] for slots that lie in the run `near` ([`Lanes::near`]).
    ///
    /// # Safety
    /// `near` came from [`Lanes::near`] of some slots for at most `self.slots()`.
    unsafe fn near_columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, near: Near) -> [V; 4];

    /// Material index of `slot` (panics unless `slot < self.slots()`).
    fn material(&self, slot: usize) -> u16;

    /// Radius and mass of `slot` (panics unless `slot < self.slots()`).
    fn size(&self, slot: usize) -> (f64, f64);
}

impl Source for Records {
    #[inline]
    fn slots(&self) -> usize {
        self.pos.len().min(self.vel.len()).min(self.spin.len()).min(self.material.len())
    }

    #[inline(always)]
    unsafe fn columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, idx: &[u32; N]) -> [V; 4] {
        let records: &[Quad] = match quantity {
            Quantity::Position => &self.pos,
            Quantity::Velocity => &self.vel,
            Quantity::Spin => &self.spin,
        };
        // SAFETY: `idx[l] < self.slots() <= records.len()` (the caller's guarantee).
        unsafe { V::columns(records, idx) }
    }

    /// Four records are four aligned loads already.
    const NEAR_RUNS: bool = false;

    #[inline(always)]
    unsafe fn near_columns<const N: usize, V: Lanes<N>>(&self, _: Quantity, _: Near) -> [V; 4] {
        unreachable!("records are not read by runs")
    }

    #[inline]
    fn material(&self, slot: usize) -> u16 {
        self.material[slot]
    }

    #[inline]
    fn size(&self, slot: usize) -> (f64, f64) {
        (self.pos[slot].0[3], self.vel[slot].0[3])
    }
}

impl Source for Particles {
    #[inline]
    fn slots(&self) -> usize {
        let p = self;
        [&p.x, &p.y, &p.z, &p.radius, &p.vx, &p.vy, &p.vz, &p.mass, &p.wx, &p.wy, &p.wz]
            .iter()
            .fold(p.material.len(), |n, c| n.min(c.len()))
    }

    #[inline(always)]
    unsafe fn columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, idx: &[u32; N]) -> [V; 4] {
        // SAFETY: `idx[l] < self.slots()`, which no column used here is shorter than (the
        // caller's guarantee).
        quantity_columns(self, quantity, |c| V::from_array(per_lane(|l| unsafe { *c.get_unchecked(idx[l] as usize) })))
    }

    /// A run is one load per column instead of one per lane (and per cache line the lanes
    /// fall in): the first spheres of a sorted list's chunk usually lie in one.
    const NEAR_RUNS: bool = true;

    #[inline(always)]
    unsafe fn near_columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, near: Near) -> [V; 4] {
        // SAFETY: the run ends within `self.slots()`, which no column used here is shorter
        // than (the caller's guarantee).
        quantity_columns(self, quantity, |c| unsafe { V::near_column(c, near) })
    }

    #[inline]
    fn material(&self, slot: usize) -> u16 {
        self.material[slot]
    }

    #[inline]
    fn size(&self, slot: usize) -> (f64, f64) {
        (self.radius[slot], self.mass[slot])
    }
}

/// The four columns of `quantity` ([`Quantity`]: the last is zero for the spin), each read
/// by `column` from the particle column it comes from.
#[inline(always)]
fn quantity_columns<const N: usize, V: Lanes<N>>(p: &Particles, quantity: Quantity, column: impl Fn(&[f64]) -> V) -> [V; 4] {
    match quantity {
        Quantity::Position => [column(&p.x), column(&p.y), column(&p.z), column(&p.radius)],
        Quantity::Velocity => [column(&p.vx), column(&p.vy), column(&p.vz), column(&p.mass)],
        Quantity::Spin => [column(&p.wx), column(&p.wy), column(&p.wz), V::splat(0.0)],
    }
}
