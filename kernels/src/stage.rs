//! The types both contact stages share, the scalar reference ([`crate::reference`]) and the
//! SIMD one ([`crate::simd`]): the table of pair laws, the pair-ordered results of a stage,
//! its tallies, and the force columns an accumulation writes.

use crate::contact::ContactForce;
use crate::hertz_mindlin::PairLaw;
use crate::particles::Particles;
use crate::vec3::Vec3;

/// Pair constants for every (material, material) pair, symmetric, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct LawTable<M = PairLaw> {
    /// Number of materials.
    pub materials: usize,
    /// `laws[a * materials + b]` for materials `a`, `b`; `laws[a*m+b] == laws[b*m+a]`.
    pub laws: Vec<M>,
}

impl<M> LawTable<M> {
    /// The law between materials `a` and `b`.
    #[inline]
    pub fn get(&self, a: u16, b: u16) -> &M {
        &self.laws[a as usize * self.materials + b as usize]
    }
}

/// Contact count and energy bookkeeping of one contact stage (sums of the
/// [`ContactForce`] energy terms), J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTally {
    /// Candidates that were in contact (overlap > 0).
    pub contacts: usize,
    /// Hertz elastic energy of the normal springs.
    pub normal_energy: f64,
    /// Energy of the tangential springs after the step.
    pub spring_energy: f64,
    /// Estimated tangential dashpot loss (sticking contacts) during the step.
    pub tangential_damping_loss: f64,
}

impl StageTally {
    /// Counts the contact `f` and adds its energy terms.
    #[inline]
    pub fn add(&mut self, f: &ContactForce) {
        self.contacts += 1;
        self.normal_energy += f.normal_energy;
        self.spring_energy += f.spring_energy;
        self.tangential_damping_loss += f.tangential_damping_loss;
    }

    /// The sum of two tallies.
    pub fn plus(&self, o: &StageTally) -> StageTally {
        StageTally {
            contacts: self.contacts + o.contacts,
            normal_energy: self.normal_energy + o.normal_energy,
            spring_energy: self.spring_energy + o.spring_energy,
            tangential_damping_loss: self.tangential_damping_loss + o.tangential_damping_loss,
        }
    }
}

/// Pair-ordered results of the contact kernel: whether each candidate touches, and for those
/// that do the force on `i` and the torque lever `c = −n × F_t`, from which `T_i = R_i c`,
/// `T_j = R_j c`. The force columns of a candidate not in contact are unspecified (a fast
/// kernel need not write them); [`crate::reference::accumulate_pairs`] skips such candidates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairForces {
    /// Whether candidate `k` is in contact (overlap > 0).
    pub in_contact: Vec<bool>,
    /// Force on `i`, N (on `j` the opposite).
    pub fx: Vec<f64>,
    /// Force on `i`, N.
    pub fy: Vec<f64>,
    /// Force on `i`, N.
    pub fz: Vec<f64>,
    /// `−n × F_t`, N.
    pub cx: Vec<f64>,
    /// `−n × F_t`, N.
    pub cy: Vec<f64>,
    /// `−n × F_t`, N.
    pub cz: Vec<f64>,
}

impl PairForces {
    /// Resizes every column to `n` entries (no allocation once the capacity suffices).
    pub fn resize(&mut self, n: usize) {
        self.in_contact.resize(n, false);
        for col in [&mut self.fx, &mut self.fy, &mut self.fz, &mut self.cx, &mut self.cy, &mut self.cz] {
            col.resize(n, 0.0);
        }
    }

    /// Stores the force and lever of candidate `k` and whether it is in contact.
    #[inline]
    pub fn set(&mut self, k: usize, in_contact: bool, f: Vec3, c: Vec3) {
        self.in_contact[k] = in_contact;
        self.fx[k] = f[0];
        self.fy[k] = f[1];
        self.fz[k] = f[2];
        self.cx[k] = c[0];
        self.cy[k] = c[1];
        self.cz[k] = c[2];
    }
}

/// The force and torque columns of the particle slots `lo .. lo + len`, borrowed for writing.
#[derive(Debug)]
pub struct ForceSums<'a> {
    /// Force, N.
    pub fx: &'a mut [f64],
    /// Force, N.
    pub fy: &'a mut [f64],
    /// Force, N.
    pub fz: &'a mut [f64],
    /// Torque, N m.
    pub tx: &'a mut [f64],
    /// Torque, N m.
    pub ty: &'a mut [f64],
    /// Torque, N m.
    pub tz: &'a mut [f64],
}

impl<'a> ForceSums<'a> {
    /// The force and torque columns of every slot of `p`, and its radii.
    pub fn of(p: &'a mut Particles) -> (ForceSums<'a>, &'a [f64]) {
        let n = p.len();
        let sums = ForceSums { fx: &mut p.fx[..n], fy: &mut p.fy[..n], fz: &mut p.fz[..n], tx: &mut p.tx[..n], ty: &mut p.ty[..n], tz: &mut p.tz[..n] };
        (sums, &p.radius[..n])
    }

    /// Slots `..mid` and `mid..` of the range.
    pub fn split_at(self, mid: usize) -> (ForceSums<'a>, ForceSums<'a>) {
        let (fx, fx_b) = self.fx.split_at_mut(mid);
        let (fy, fy_b) = self.fy.split_at_mut(mid);
        let (fz, fz_b) = self.fz.split_at_mut(mid);
        let (tx, tx_b) = self.tx.split_at_mut(mid);
        let (ty, ty_b) = self.ty.split_at_mut(mid);
        let (tz, tz_b) = self.tz.split_at_mut(mid);
        (ForceSums { fx, fy, fz, tx, ty, tz }, ForceSums { fx: fx_b, fy: fy_b, fz: fz_b, tx: tx_b, ty: ty_b, tz: tz_b })
    }
}

/// Power of the contact forces of one stage on the current velocities, W, split into the
/// parts that the energy bookkeeping needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactPower {
    /// Power of the normal dashpots, `(F·n − k_n δ)(v_rel·n)` summed (≤ 0: dissipative).
    pub normal_damping: f64,
    /// Power of the tangential forces, `F_t·v_rel` summed.
    pub tangential: f64,
}

impl ContactPower {
    /// The sum of two powers.
    pub fn plus(&self, o: &ContactPower) -> ContactPower {
        ContactPower { normal_damping: self.normal_damping + o.normal_damping, tangential: self.tangential + o.tangential }
    }
}

/// Elastic energies held by contacts, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElasticEnergy {
    /// Hertz potential of the normal springs, `Σ 2/5 k_n δ²`.
    pub normal: f64,
    /// Energy of the tangential springs, `Σ ½ k_t |ξ|²`.
    pub spring: f64,
}

