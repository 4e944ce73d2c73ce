//! Velocity-Verlet integration of translation and rotation over particle columns
//! (docs/model.md, "Equations of motion": half kick, drift, force, half kick, as LIGGGHTS's
//! `fix nve/sphere`).

/// One velocity component after a half kick: `v + (f/m + g) h`. Every kick below is made of
/// this operation (and [`spun`], [`drifted`]), so the column passes and the one-pass
/// half-steps give the same bits.
#[inline(always)]
fn kicked(v: f64, f: f64, inv_mass: f64, g: f64, h: f64) -> f64 {
    v + (f * inv_mass + g) * h
}

/// One angular velocity component after a half kick: `ω + (T/I) h`.
#[inline(always)]
fn spun(w: f64, t: f64, inv_inertia: f64, h: f64) -> f64 {
    w + t * inv_inertia * h
}

// lemma drifted: begin
/// One position component after a drift: `x + v Δt`.
#[inline(always)]
fn drifted(x: f64, v: f64, dt: f64) -> f64 {
    x + v * dt
}
// lemma drifted: end

/// Half kick of one velocity column: `v ← v + (f/m + g) h` with `h = Δt/2`.
#[inline]
pub fn kick(v: &mut [f64], f: &[f64], inv_mass: &[f64], g: f64, h: f64) {
    for ((v, &f), &im) in v.iter_mut().zip(f).zip(inv_mass) {
        *v = kicked(*v, f, im, g, h);
    }
}

/// Half kick of one angular velocity column: `ω ← ω + (T/I) h`.
#[inline]
pub fn spin_kick(w: &mut [f64], t: &[f64], inv_inertia: &[f64], h: f64) {
    for ((w, &t), &ii) in w.iter_mut().zip(t).zip(inv_inertia) {
        *w = spun(*w, t, ii, h);
    }
}

/// Drift of one position column: `x ← x + v Δt`.
#[inline]
pub fn drift(x: &mut [f64], v: &[f64], dt: f64) {
    for (x, &v) in x.iter_mut().zip(v) {
        *x = drifted(*x, v, dt);
    }
}

/// Half kick of every particle: `v ← v + (F/m + g) h`, `ω ← ω + (T/I) h` with `h = Δt/2`.
#[inline]
pub fn half_kick(p: &mut crate::particles::Particles, g: [f64; 3], h: f64) {
    let crate::particles::Particles { vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, inv_mass, inv_inertia, .. } = p;
    kicks([vx, vy, vz], [wx, wy, wz], [fx, fy, fz], [tx, ty, tz], inv_mass, inv_inertia, g, h);
}

/// The half kicks of [`kick`] and [`spin_kick`] of the three components in one pass over the
/// particles (the same operations, so the same bits): `v ← v + (F/m + g) h`,
/// `ω ← ω + (T/I) h`. All slices have the length of `inv_mass`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn kicks(velocity: [&mut [f64]; 3], spin: [&mut [f64]; 3], force: [&[f64]; 3], torque: [&[f64]; 3], inv_mass: &[f64], inv_inertia: &[f64], g: [f64; 3], h: f64) {
    let n = inv_mass.len();
    let [vx, vy, vz] = velocity.map(|c| &mut c[..n]);
    let [wx, wy, wz] = spin.map(|c| &mut c[..n]);
    let [fx, fy, fz] = force.map(|c| &c[..n]);
    let [tx, ty, tz] = torque.map(|c| &c[..n]);
    let inv_inertia = &inv_inertia[..n];
    for k in 0..n {
        let (im, ii) = (inv_mass[k], inv_inertia[k]);
        (vx[k], vy[k], vz[k]) = (kicked(vx[k], fx[k], im, g[0], h), kicked(vy[k], fy[k], im, g[1], h), kicked(vz[k], fz[k], im, g[2], h));
        (wx[k], wy[k], wz[k]) = (spun(wx[k], tx[k], ii, h), spun(wy[k], ty[k], ii, h), spun(wz[k], tz[k], ii, h));
    }
}

/// The first half of a velocity-Verlet step with the travels of [`crate::horizon`], in one
/// pass: per particle the half kicks `v ← v + (F/m + g) h`, `ω ← ω + (T/I) h` with
/// `h = Δt/2`, the drift `x ← x + v Δt` and [`crate::horizon::advanced_travel`]. These are
/// the operations of [`kick`], [`spin_kick`], [`drift`] and
/// [`crate::horizon::advance_travel`] run one after the other, so the bits are theirs; each
/// particle's columns are read and written once instead of once per pass. `frame` holds the
/// particles' frame velocities (three columns). All slices have the length of `travel`.
/// Returns the largest `|v|²` and `|v − V|²` of the new velocities, `V` being `list_frame`
/// (0 without particles; NaN ones passed over, as a fold with `f64::max` from 0 does): what
/// the skin criterion needs, found in the same pass.
///
/// With `pending_kick` the second half kick of the step before comes first, in the same
/// pass: per particle the half kick with the step's forces twice (the one that ends the last
/// step, then the one that starts this one: the same `F` and `T`, as in velocity Verlet),
/// then the drift and the travel. These are the operations of [`kicks`] followed by this
/// function without it, so the bits are theirs; the velocities, forces and inverse masses are
/// read once for both kicks instead of once per pass.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn kick_drift_travel(
    position: [&mut [f64]; 3],
    velocity: [&mut [f64]; 3],
    spin: [&mut [f64]; 3],
    force: [&[f64]; 3],
    torque: [&[f64]; 3],
    inv_mass: &[f64],
    inv_inertia: &[f64],
    travel: &mut [f64],
    g: [f64; 3],
    frame: [&[f64]; 3],
    list_frame: [f64; 3],
    dt: f64,
    pending_kick: bool,
) -> [f64; 2] {
    if pending_kick {
        kicks_drift_travel::<2>(position, velocity, spin, force, torque, inv_mass, inv_inertia, travel, g, frame, list_frame, dt)
    } else {
        kicks_drift_travel::<1>(position, velocity, spin, force, torque, inv_mass, inv_inertia, travel, g, frame, list_frame, dt)
    }
}

/// `KICKS` half kicks (1 or 2, each `v ← v + (F/m + g) h`, `ω ← ω + (T/I) h` with the same
/// forces), the drift and the travel, particle by particle.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kicks_drift_travel<const KICKS: usize>(
    position: [&mut [f64]; 3],
    velocity: [&mut [f64]; 3],
    spin: [&mut [f64]; 3],
    force: [&[f64]; 3],
    torque: [&[f64]; 3],
    inv_mass: &[f64],
    inv_inertia: &[f64],
    travel: &mut [f64],
    g: [f64; 3],
    frame: [&[f64]; 3],
    list_frame: [f64; 3],
    dt: f64,
) -> [f64; 2] {
    let n = travel.len();
    let h = 0.5 * dt;
    let [x, y, z] = position.map(|c| &mut c[..n]);
    let [vx, vy, vz] = velocity.map(|c| &mut c[..n]);
    let [wx, wy, wz] = spin.map(|c| &mut c[..n]);
    let [fx, fy, fz] = force.map(|c| &c[..n]);
    let [tx, ty, tz] = torque.map(|c| &c[..n]);
    let (inv_mass, inv_inertia) = (&inv_mass[..n], &inv_inertia[..n]);
    let [frame_x, frame_y, frame_z] = frame.map(|c| &c[..n]);
    let step = crate::horizon::travel_step(dt);
    let [ux, uy, uz] = list_frame;
    let (mut speed2, mut frame_speed2) = (0i64, 0i64);
    for k in 0..n {
        let (im, ii) = (inv_mass[k], inv_inertia[k]);
        let (mut v, mut w) = ([vx[k], vy[k], vz[k]], [wx[k], wy[k], wz[k]]);
        for _ in 0..KICKS {
            v = [kicked(v[0], fx[k], im, g[0], h), kicked(v[1], fy[k], im, g[1], h), kicked(v[2], fz[k], im, g[2], h)];
            w = [spun(w[0], tx[k], ii, h), spun(w[1], ty[k], ii, h), spun(w[2], tz[k], ii, h)];
        }
        (vx[k], vy[k], vz[k]) = (v[0], v[1], v[2]);
        (wx[k], wy[k], wz[k]) = (w[0], w[1], w[2]);
        let p = [drifted(x[k], v[0], dt), drifted(y[k], v[1], dt), drifted(z[k], v[2], dt)];
        (x[k], y[k], z[k]) = (p[0], p[1], p[2]);
        travel[k] = crate::horizon::advanced_travel(travel[k], p, v, [frame_x[k], frame_y[k], frame_z[k]], step);
        let (dx, dy, dz) = (v[0] - ux, v[1] - uy, v[2] - uz);
        speed2 = speed2.max(square_bits(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
        frame_speed2 = frame_speed2.max(square_bits(dx * dx + dy * dy + dz * dz));
    }
    [f64::from_bits(speed2 as u64), f64::from_bits(frame_speed2 as u64)]
}

/// A sum of squares (`≥ +0` or NaN) as an integer that orders as the values do: its bits,
/// and 0 (the bits of `+0`) for NaN, which the maxima pass over as `f64::max` does. The
/// largest of these integers is the bits of the largest value, and an integer maximum over a
/// loop vectorises where `f64::max` does not.
#[inline(always)]
fn square_bits(sum: f64) -> i64 {
    if sum >= 0.0 { sum.to_bits() as i64 } else { 0 }
}
