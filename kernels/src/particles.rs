//! Particle storage in structure-of-arrays: one contiguous `f64` column per quantity.

use crate::vec3::Vec3;

/// All particles of a world, one column per quantity, indexed by storage slot.
///
/// The storage order may be permuted (Morton sorting); `id` holds each slot's stable id,
/// under which every output reports the particle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Position, m.
    pub x: Vec<f64>,
    /// Position, m.
    pub y: Vec<f64>,
    /// Position, m.
    pub z: Vec<f64>,
    /// Velocity, m/s.
    pub vx: Vec<f64>,
    /// Velocity, m/s.
    pub vy: Vec<f64>,
    /// Velocity, m/s.
    pub vz: Vec<f64>,
    /// Angular velocity, rad/s.
    pub wx: Vec<f64>,
    /// Angular velocity, rad/s.
    pub wy: Vec<f64>,
    /// Angular velocity, rad/s.
    pub wz: Vec<f64>,
    /// Force, N.
    pub fx: Vec<f64>,
    /// Force, N.
    pub fy: Vec<f64>,
    /// Force, N.
    pub fz: Vec<f64>,
    /// Torque, N m.
    pub tx: Vec<f64>,
    /// Torque, N m.
    pub ty: Vec<f64>,
    /// Torque, N m.
    pub tz: Vec<f64>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// `1/m`, 1/kg.
    pub inv_mass: Vec<f64>,
    /// `1/I` with `I = 2/5 m R²` (solid sphere), 1/(kg m²).
    pub inv_inertia: Vec<f64>,
    /// Index into the world's material table.
    pub material: Vec<u16>,
    /// Stable id (the order of the particle in its scene).
    pub id: Vec<u32>,
}

/// One particle's initial state, for [`Particles::push`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Position, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Material index.
    pub material: u16,
}

impl Particles {
    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one solid sphere; its stable id is its position in the order of pushes.
    pub fn push(&mut self, p: ParticleInit) {
        let id = self.len() as u32;
        self.x.push(p.position[0]);
        self.y.push(p.position[1]);
        self.z.push(p.position[2]);
        self.vx.push(p.velocity[0]);
        self.vy.push(p.velocity[1]);
        self.vz.push(p.velocity[2]);
        self.wx.push(p.angular_velocity[0]);
        self.wy.push(p.angular_velocity[1]);
        self.wz.push(p.angular_velocity[2]);
        for col in [&mut self.fx, &mut self.fy, &mut self.fz, &mut self.tx, &mut self.ty, &mut self.tz] {
            col.push(0.0);
        }
        self.radius.push(p.radius);
        self.mass.push(p.mass);
        self.inv_mass.push(1.0 / p.mass);
        self.inv_inertia.push(1.0 / crate::material::sphere_inertia(p.mass, p.radius));
        self.material.push(p.material);
        self.id.push(id);
    }

    /// Position of slot `k`.
    #[inline]
    pub fn position(&self, k: usize) -> Vec3 {
        [self.x[k], self.y[k], self.z[k]]
    }

    /// Velocity of slot `k`.
    #[inline]
    pub fn velocity(&self, k: usize) -> Vec3 {
        [self.vx[k], self.vy[k], self.vz[k]]
    }

    /// Angular velocity of slot `k`.
    #[inline]
    pub fn angular_velocity(&self, k: usize) -> Vec3 {
        [self.wx[k], self.wy[k], self.wz[k]]
    }

    /// Force on slot `k`.
    #[inline]
    pub fn force(&self, k: usize) -> Vec3 {
        [self.fx[k], self.fy[k], self.fz[k]]
    }

    /// Torque on slot `k`.
    #[inline]
    pub fn torque(&self, k: usize) -> Vec3 {
        [self.tx[k], self.ty[k], self.tz[k]]
    }

    /// Sets every force and torque to `+0.0`.
    pub fn clear_forces(&mut self) {
        for col in [&mut self.fx, &mut self.fy, &mut self.fz, &mut self.tx, &mut self.ty, &mut self.tz] {
            col.fill(0.0);
        }
    }

    /// Reorders every column so that new slot `k` holds old slot `order[k]` (a gather).
    /// `scratch` is reused storage; nothing is allocated once it has grown to `len()`.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        let f = &mut scratch.f64s;
        for col in [
            &mut self.x, &mut self.y, &mut self.z, &mut self.vx, &mut self.vy, &mut self.vz, &mut self.wx,
            &mut self.wy, &mut self.wz, &mut self.fx, &mut self.fy, &mut self.fz, &mut self.tx, &mut self.ty,
            &mut self.tz, &mut self.radius, &mut self.mass, &mut self.inv_mass, &mut self.inv_inertia,
        ] {
            gather(col, order, f);
        }
        gather(&mut self.material, order, &mut scratch.u16s);
        gather(&mut self.id, order, &mut scratch.u32s);
    }
}

/// Reusable buffers for [`Particles::permute`].
#[derive(Clone, Debug, Default)]
pub struct PermuteScratch {
    f64s: Vec<f64>,
    u16s: Vec<u16>,
    u32s: Vec<u32>,
}

/// `col ← [col[order[0]], col[order[1]], …]` through `scratch`.
fn gather<T: Copy>(col: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| col[k as usize]));
    core::mem::swap(col, scratch);
}
