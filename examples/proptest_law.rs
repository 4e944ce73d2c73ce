//! Property-testing one's own contact law with `granula::testing`: a linear spring–dashpot
//! normal law with a Coulomb-capped tangential spring, run through the toolkit's checkers.
//!
//! `cargo run --release --example proptest_law` prints each checker's verdict; the linear law
//! passes the energy and Coulomb checks and fails the restitution check against the Hertz
//! damping formula it was not built for — the toolkit shows the shrunk counterexample. It
//! exits non-zero if a verdict differs from that.

use granula::kernels::contact::{ContactForce, ContactKinematics, ContactModel};
use granula::kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use granula::testing::{check_coulomb_limit, check_no_energy_gain, check_restitution, impact_setups, ImpactSetup};

/// `F_n = k δ − c v_n` (never attractive) with `c` from the linear-oscillator damping ratio of
/// e; `F_t = −k_t ξ`, capped at μ F_n with the spring reset to the cap.
#[derive(Clone, Copy, Debug)]
struct LinearSpringDashpot {
    stiffness: f64,
    mass: f64,
    restitution: f64,
    friction: f64,
}

impl LinearSpringDashpot {
    fn for_setup(s: &ImpactSetup) -> Self {
        let mass = 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3) * s.density;
        LinearSpringDashpot { stiffness: 1e7, mass, restitution: s.restitution, friction: s.friction }
    }
}

impl ContactModel for LinearSpringDashpot {
    type History = Vec3;

    fn force(&self, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
        let ln_e = self.restitution.ln();
        let zeta = -ln_e / (std::f64::consts::PI * std::f64::consts::PI + ln_e * ln_e).sqrt();
        let damping = 2.0 * zeta * (self.stiffness * self.mass).sqrt();
        let v_n = dot(c.relative_velocity, c.normal);
        let f_n = (self.stiffness * c.overlap - damping * v_n).max(0.0);
        let v_t = sub(c.relative_velocity, scale(c.normal, v_n));
        let k_t = 0.5 * self.stiffness;
        *spring = add(sub(*spring, scale(c.normal, dot(*spring, c.normal))), scale(v_t, dt));
        let mut f_t = scale(*spring, -k_t);
        let limit = self.friction * f_n;
        if norm(f_t) > limit {
            f_t = if norm(f_t) > 0.0 { scale(f_t, limit / norm(f_t)) } else { [0.0; 3] };
            *spring = scale(f_t, -1.0 / k_t);
        }
        ContactForce {
            force: add(scale(c.normal, f_n), f_t),
            tangential: f_t,
            normal: f_n,
            normal_energy: self.elastic_energy(c.radius, c.overlap, spring).0,
            spring_energy: self.elastic_energy(c.radius, c.overlap, spring).1,
            tangential_damping_loss: 0.0,
            sliding: norm(f_t) >= limit,
        }
    }
    fn elastic_energy(&self, _radius: f64, overlap: f64, spring: &Vec3) -> (f64, f64) {
        (0.5 * self.stiffness * overlap * overlap, 0.5 * 0.5 * self.stiffness * dot(*spring, *spring))
    }
    fn elastic_normal_force(&self, _radius: f64, overlap: f64) -> f64 {
        self.stiffness * overlap
    }
    fn friction(&self) -> Option<f64> {
        Some(self.friction)
    }
}

fn main() {
    let setups = impact_setups(0.3..=1.0, 0.0..=1.0);
    let energy = check_no_energy_gain(&setups, 64, 1e-3, LinearSpringDashpot::for_setup);
    let coulomb = check_coulomb_limit(&setups, 64, 1e-12, LinearSpringDashpot::for_setup);
    // The damping is the linear oscillator's for e; with the force clipped at zero (never
    // attractive) the ball leaves faster than e (0.40 for e = 0.3), which the check finds.
    let restitution = check_restitution(&setups, 64, 1e-3, LinearSpringDashpot::for_setup);
    println!("no energy gain: {}", energy.as_ref().map_or_else(|e| format!("FAILS: {e}"), |_| "passes".into()));
    println!("Coulomb limit:  {}", coulomb.as_ref().map_or_else(|e| format!("FAILS: {e}"), |_| "passes".into()));
    println!("restitution:    {}", restitution.as_ref().map_or_else(|e| format!("FAILS: {e}"), |_| "passes".into()));
    if energy.is_err() || coulomb.is_err() || restitution.is_ok() {
        std::process::exit(1);
    }
}
