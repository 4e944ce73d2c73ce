//! The world's part of a checkpoint: everything the next step depends on that the scene and
//! the options do not give, written and read in one fixed order.

use granula_kernels::horizon;
use granula_kernels::stage::StageTally;

use super::{Decoder, Encoder};
use crate::world::Trapezoid;
use crate::world::World;

/// Writes everything the next step depends on that the scene and options do not give
/// (see `crate::checkpoint`).
pub(super) fn encode(world: &World, e: &mut Encoder) {
    let p = &world.particles;
    for c in [&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia] {
        e.f64s(c);
    }
    e.u16s(&p.material);
    e.u32s(&p.id);
    e.f64(world.time);
    e.u64(world.step);
    let (c, f) = (&world.contacts, &world.forces);
    for (list, springs) in [(&c.pairs, &c.pairs.springs), (&c.walls, &c.walls.springs)] {
        e.u32s(&list.first);
        e.u32s(&list.second);
        e.u64s(&list.keys);
        e.vec3s(springs);
    }
    let h = &c.horizons;
    e.f64s(&h.horizons.iter().map(|&h| f64::from(h)).collect::<Vec<_>>());
    e.f64s(&h.travel);
    for frame in &h.frames {
        e.f64s(frame);
    }
    e.u64(h.steps_since_build);
    let s = &world.upkeep.stats;
    for v in [s.builds, s.resorts, s.listed, s.evaluated] {
        e.u64(v);
    }
    e.f64(s.displacement);
    e.f64(s.displacement_since_sort);
    for c in s.frame {
        e.f64(c);
    }
    e.f64(s.frame_displacement);
    let l = &world.ledger;
    for tz in [&l.normal_damping, &l.tangential] {
        e.f64(tz.sum);
        e.u64(u64::from(tz.first.is_some()));
        e.f64(tz.first.unwrap_or(0.0));
        e.f64(tz.last);
    }
    e.f64(l.tangential_damping);
    e.f64(l.initial_spring_energy);
    e.f64(l.gravity_work);
    for tally in [&f.pair_tally, &f.wall_tally] {
        e.u64(tally.contacts as u64);
        e.f64(tally.normal_energy);
        e.f64(tally.spring_energy);
        e.f64(tally.tangential_damping_loss);
    }
    e.vec3s(&f.wall_force);
}

/// Reads what [`encode`] wrote into `world` (built from the same scene and options);
/// checks that every column has the particle count and every slot is in range.
pub(super) fn decode(world: &mut World, d: &mut Decoder<'_>) -> Result<(), String> {
    let n = world.particles.len();
    // What the scene fixes for each particle, by stable id: the checkpoint must agree.
    let fresh = world.particles.clone();
    let mut slot_of_id = vec![0usize; n];
    for (k, &id) in fresh.id.iter().enumerate() {
        slot_of_id[id as usize] = k;
    }
    let column = |d: &mut Decoder<'_>, name: &str| -> Result<Vec<f64>, String> {
        let c = d.f64s()?;
        if c.len() != n {
            return Err(format!("particle column {name} has {} entries, the scene {n} particles", c.len()));
        }
        Ok(c)
    };
    let p = &mut world.particles;
    for (name, c) in [
        ("x", &mut p.x), ("y", &mut p.y), ("z", &mut p.z), ("vx", &mut p.vx), ("vy", &mut p.vy), ("vz", &mut p.vz),
        ("wx", &mut p.wx), ("wy", &mut p.wy), ("wz", &mut p.wz), ("fx", &mut p.fx), ("fy", &mut p.fy), ("fz", &mut p.fz),
        ("tx", &mut p.tx), ("ty", &mut p.ty), ("tz", &mut p.tz), ("radius", &mut p.radius), ("mass", &mut p.mass),
        ("inv_mass", &mut p.inv_mass), ("inv_inertia", &mut p.inv_inertia),
    ] {
        *c = column(d, name)?;
    }
    p.material = d.u16s()?;
    p.id = d.u32s()?;
    if p.material.len() != n || p.id.len() != n {
        return Err("particle ids or materials do not match the particle count".into());
    }
    let mut seen = vec![false; n];
    for &id in &p.id {
        match seen.get_mut(id as usize) {
            Some(s) if !*s => *s = true,
            _ => return Err(format!("particle id {id} is out of range or repeated")),
        }
    }
    for k in 0..n {
        let f = slot_of_id[p.id[k] as usize];
        let same = p.material[k] == fresh.material[f]
            && [(p.radius[k], fresh.radius[f]), (p.mass[k], fresh.mass[f]), (p.inv_mass[k], fresh.inv_mass[f]), (p.inv_inertia[k], fresh.inv_inertia[f])]
                .iter()
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            return Err(format!("particle {}: material, radius or mass differ from the scene's", p.id[k]));
        }
    }
    world.time = d.f64()?;
    world.step = d.u64()?;
    let walls = world.walls.bodies.len() as u32;
    let c = &mut world.contacts;
    for (k, list) in [&mut c.pairs, &mut c.walls].into_iter().enumerate() {
        list.first = d.u32s()?;
        list.second = d.u32s()?;
        list.keys = d.u64s()?;
        list.springs = d.vec3s()?;
        let m = list.first.len();
        if list.second.len() != m || list.keys.len() != m || list.springs.len() != m {
            return Err("a contact list's columns differ in length".into());
        }
        let bad = list.first.iter().zip(&list.second).any(|(&a, &b)| {
            (a as usize) >= n || if k == 0 { (b as usize) >= n || a >= b } else { b >= walls }
        });
        if bad {
            return Err("a contact list refers to a particle or wall that does not exist".into());
        }
    }
    let h = &mut c.horizons;
    h.horizons = d.f64s()?.into_iter().map(horizon::stored_horizon).collect();
    h.travel = d.f64s()?;
    for frame in &mut h.frames {
        *frame = d.f64s()?;
    }
    h.steps_since_build = d.u64()?;
    if h.horizons.len() != c.pairs.first.len() || h.travel.len() != n || h.frames.iter().any(|f| f.len() != n) {
        return Err("horizons, travels or frames do not match the contact list or the particles".into());
    }
    h.set_frame_speeds(&c.pairs.first, &c.pairs.second);
    let s = &mut world.upkeep.stats;
    s.builds = d.u64()?;
    s.resorts = d.u64()?;
    s.listed = d.u64()?;
    s.evaluated = d.u64()?;
    s.displacement = d.f64()?;
    s.displacement_since_sort = d.f64()?;
    s.frame = [d.f64()?, d.f64()?, d.f64()?];
    s.frame_displacement = d.f64()?;
    for k in 0..2 {
        let sum = d.f64()?;
        let has_first = d.u64()? != 0;
        let first = d.f64()?;
        let last = d.f64()?;
        let tz = Trapezoid { sum, first: has_first.then_some(first), last };
        if k == 0 {
            world.ledger.normal_damping = tz;
        } else {
            world.ledger.tangential = tz;
        }
    }
    world.ledger.tangential_damping = d.f64()?;
    world.ledger.initial_spring_energy = d.f64()?;
    world.ledger.gravity_work = d.f64()?;
    for k in 0..2 {
        let tally = StageTally { contacts: d.u64()? as usize, normal_energy: d.f64()?, spring_energy: d.f64()?, tangential_damping_loss: d.f64()? };
        if k == 0 {
            world.forces.pair_tally = tally;
        } else {
            world.forces.wall_tally = tally;
        }
    }
    let wall_force = d.vec3s()?;
    if wall_force.len() != world.forces.wall_force.len() {
        return Err("wall force parts do not match the scene's walls".into());
    }
    world.forces.wall_force = wall_force;
    // Buffers of the last evaluation (pair_contacts): empty until the next step.
    world.forces.forget_awake();
    Ok(())
}

