//! Velocity-Verlet integration of translation and rotation over particle columns
//! (MODEL.md, "Equations of motion": half kick, drift, force, half kick, as LIGGGHTS's
//! `fix nve/sphere`).

/// Half kick of one velocity column: `v ← v + (f/m + g) h` with `h = Δt/2`.
#[inline]
pub fn kick(v: &mut [f64], f: &[f64], inv_mass: &[f64], g: f64, h: f64) {
    for ((v, &f), &im) in v.iter_mut().zip(f).zip(inv_mass) {
        *v += (f * im + g) * h;
    }
}

/// Half kick of one angular velocity column: `ω ← ω + (T/I) h`.
#[inline]
pub fn spin_kick(w: &mut [f64], t: &[f64], inv_inertia: &[f64], h: f64) {
    for ((w, &t), &ii) in w.iter_mut().zip(t).zip(inv_inertia) {
        *w += t * ii * h;
    }
}

/// Drift of one position column: `x ← x + v Δt`.
#[inline]
pub fn drift(x: &mut [f64], v: &[f64], dt: f64) {
    for (x, &v) in x.iter_mut().zip(v) {
        *x += v * dt;
    }
}

/// Half kick of every particle: `v ← v + (F/m + g) h`, `ω ← ω + (T/I) h` with `h = Δt/2`.
#[inline]
pub fn half_kick(p: &mut crate::particles::Particles, g: [f64; 3], h: f64) {
    kick(&mut p.vx, &p.fx, &p.inv_mass, g[0], h);
    kick(&mut p.vy, &p.fy, &p.inv_mass, g[1], h);
    kick(&mut p.vz, &p.fz, &p.inv_mass, g[2], h);
    spin_kick(&mut p.wx, &p.tx, &p.inv_inertia, h);
    spin_kick(&mut p.wy, &p.ty, &p.inv_inertia, h);
    spin_kick(&mut p.wz, &p.tz, &p.inv_inertia, h);
}
