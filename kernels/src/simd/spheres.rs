//! Where the contact pass reads the spheres: the step's [`Records`], the particle columns
//! themselves, or the columns of spheres of one size ([`Spheres`]). All give the kernel the
//! same values, hence the same bits.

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
/// * [`Spheres::Uniform`]: the columns of particles that all have one radius and one mass
///   ([`UniformSpheres::of`]): the radii and masses are not read per lane but splatted, and
///   the effective radius and mass of every pair are those of slot 0 with itself, found
///   once. The same values as [`Spheres::Columns`], two fewer columns to gather: the
///   faster read of a monodisperse packing.
#[derive(Clone, Copy, Debug)]
pub enum Spheres<'a> {
    /// Records loaded from the particles after their last change.
    Records(&'a Records),
    /// The particles' columns.
    Columns(&'a Particles),
    /// The columns of particles of one radius and one mass.
    Uniform(UniformSpheres<'a>),
}

/// The columns of particles that all have the radius and the mass of slot 0, bitwise: found
/// by [`UniformSpheres::of`], and holding the particles borrowed, so that they keep it.
#[derive(Clone, Copy, Debug)]
pub struct UniformSpheres<'a> {
    particles: &'a Particles,
    radius: f64,
    mass: f64,
}

impl<'a> UniformSpheres<'a> {
    /// `p` if every particle has the radius and the mass of slot 0 (bitwise; one pass over
    /// both columns), else `None` (also for no particles).
    pub fn of(p: &'a Particles) -> Option<Self> {
        let (radius, mass) = (*p.radius.first()?, *p.mass.first()?);
        // A fold without early exit, which the compiler vectorises.
        let all = |c: &[f64], v: f64| c.iter().fold(true, |same, x| same & (x.to_bits() == v.to_bits()));
        (all(&p.radius, radius) && all(&p.mass, mass)).then_some(UniformSpheres { particles: p, radius, mass })
    }
}

impl<'a> From<UniformSpheres<'a>> for Spheres<'a> {
    fn from(spheres: UniformSpheres<'a>) -> Self {
        Spheres::Uniform(spheres)
    }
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

    /// Whether every slot has the radius and mass of slot 0 ([`Source::size`]`(0)`): the
    /// fourth columns of [`Quantity::Position`] and [`Quantity::Velocity`] are then those
    /// two values in every lane.
    const UNIFORM: bool;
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

    const UNIFORM: bool = false;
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
        // SAFETY: the caller's guarantee.
        unsafe { lane_columns(self, quantity, None, idx) }
    }

    /// A run is one load per column instead of one per lane (and per cache line the lanes
    /// fall in): the first spheres of a sorted list's chunk usually lie in one.
    const NEAR_RUNS: bool = true;

    #[inline(always)]
    unsafe fn near_columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, near: Near) -> [V; 4] {
        // SAFETY: the caller's guarantee.
        unsafe { run_columns(self, quantity, None, near) }
    }

    #[inline]
    fn material(&self, slot: usize) -> u16 {
        self.material[slot]
    }

    #[inline]
    fn size(&self, slot: usize) -> (f64, f64) {
        (self.radius[slot], self.mass[slot])
    }

    const UNIFORM: bool = false;
}

impl Source for UniformSpheres<'_> {
    #[inline]
    fn slots(&self) -> usize {
        self.particles.slots()
    }

    #[inline(always)]
    unsafe fn columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, idx: &[u32; N]) -> [V; 4] {
        // SAFETY: `self.slots()` is the particles' (the caller's guarantee).
        unsafe { lane_columns(self.particles, quantity, Some((self.radius, self.mass)), idx) }
    }

    const NEAR_RUNS: bool = true;

    #[inline(always)]
    unsafe fn near_columns<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, near: Near) -> [V; 4] {
        // SAFETY: `self.slots()` is the particles' (the caller's guarantee).
        unsafe { run_columns(self.particles, quantity, Some((self.radius, self.mass)), near) }
    }

    #[inline]
    fn material(&self, slot: usize) -> u16 {
        self.particles.material[slot]
    }

    /// The one radius and mass (every slot's, by [`UniformSpheres::of`]); panics unless
    /// `slot < self.slots()`, as the other sources.
    #[inline]
    fn size(&self, slot: usize) -> (f64, f64) {
        assert!(slot < self.slots(), "slot {slot} of {} spheres", self.slots());
        (self.radius, self.mass)
    }

    const UNIFORM: bool = true;
}

/// [`quantity_columns`] of the slots `idx[l]`, lane by lane.
///
/// # Safety
/// Every `idx[l] < p.slots()`.
#[inline(always)]
unsafe fn lane_columns<const N: usize, V: Lanes<N>>(p: &Particles, quantity: Quantity, sizes: Option<(f64, f64)>, idx: &[u32; N]) -> [V; 4] {
    // SAFETY: no column read here is shorter than `p.slots()` (the caller's guarantee).
    quantity_columns(p, quantity, sizes, |c| V::from_array(per_lane(|l| unsafe { *c.get_unchecked(idx[l] as usize) })))
}

/// [`quantity_columns`] of the slots of the run `near`, one load per column.
///
/// # Safety
/// `near` came from [`Lanes::near`] of some slots for at most `p.slots()`.
#[inline(always)]
unsafe fn run_columns<const N: usize, V: Lanes<N>>(p: &Particles, quantity: Quantity, sizes: Option<(f64, f64)>, near: Near) -> [V; 4] {
    // SAFETY: the run ends within `p.slots()`, which no column read here is shorter than
    // (the caller's guarantee).
    quantity_columns(p, quantity, sizes, |c| unsafe { V::near_column(c, near) })
}

/// The four columns of `quantity` ([`Quantity`]: the last is zero for the spin), each read
/// by `column` from the particle column it comes from; with `sizes = Some((R, m))` (every
/// particle's radius and mass) the radii and masses are `R` and `m` splatted instead of read.
#[inline(always)]
fn quantity_columns<const N: usize, V: Lanes<N>>(p: &Particles, quantity: Quantity, sizes: Option<(f64, f64)>, column: impl Fn(&[f64]) -> V) -> [V; 4] {
    // Plain matches, no closures or `Option` combinators: what is not inlined into the
    // contact stage's AVX-512 copy is compiled without AVX-512, its lane operations calls.
    match quantity {
        Quantity::Position => {
            let radius = match sizes {
                Some((radius, _)) => V::splat(radius),
                None => column(&p.radius),
            };
            [column(&p.x), column(&p.y), column(&p.z), radius]
        }
        Quantity::Velocity => {
            let mass = match sizes {
                Some((_, mass)) => V::splat(mass),
                None => column(&p.mass),
            };
            [column(&p.vx), column(&p.vy), column(&p.vz), mass]
        }
        Quantity::Spin => [column(&p.wx), column(&p.wy), column(&p.wz), V::splat(0.0)],
    }
}
