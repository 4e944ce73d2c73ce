//! The pack as a job: the phases in order, the state carried between them, and the
//! checkpoint that lets a stopped pack continue to the same packing bit for bit.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::options::encode_options;
use super::place::place;
use super::separate::{separate, Sweeps};
use super::settle::{settle, settle_phase, settle_scene};
use super::{measure, PackControl, PackError, PackPhase, PackProgress, PackReport, Packing, PackOptions, PhaseReport};
use crate::checkpoint::{fnv1a, Decoder, Encoder};
use crate::world::{World, WorldOptions};

/// The state carried from one phase to the next, by ball index (stable id).
#[derive(Default)]
pub(super) struct State {
    pub(super) position: Vec<[f64; 3]>,
    pub(super) velocity: Vec<[f64; 3]>,
    pub(super) spin: Vec<[f64; 3]>,
}

/// A phase stopped before its end, to be continued.
pub(super) enum Paused {
    /// A dynamic phase: its world (the phase's scene is rebuilt from the state at its start,
    /// which the phase leaves untouched until it ends).
    Settle(Box<World>),
    /// A separation: its sweep bookkeeping (the positions are the state's).
    Separation(Sweeps),
}

/// What a phase ended with.
pub(super) enum PhaseEnd {
    Done(PhaseReport),
    /// Stopped within the phase, with its wall-clock seconds so far; `true`: to halt the
    /// pack, `false`: for a periodic checkpoint.
    Paused(Paused, f64, bool),
}

/// A pack in progress.
pub(super) struct PackJob {
    pub(super) options: PackOptions,
    pub(super) packing: PathBuf,
    /// The phases done, in order.
    pub(super) phases: Vec<PhaseReport>,
    /// The state after them (during a separation: its current positions).
    pub(super) state: State,
    /// The phase in progress, if stopped within it, and its wall-clock seconds so far.
    pub(super) paused: Option<(Paused, f64)>,
    /// Wall-clock seconds of the pieces before this one.
    pub(super) seconds_before: f64,
}

/// The phases of a pack of `o`, in order: placement, pour, freeze, then a separation and a
/// settling per modulus of [`PackOptions::settle_moduli`].
fn phases(o: &PackOptions) -> Vec<PackPhase> {
    let mut v = vec![PackPhase::Placement, PackPhase::Pour, PackPhase::Freeze];
    for k in 0..o.settle_moduli().len() {
        v.push(PackPhase::Separation(k as u8 + 1));
        v.push(PackPhase::Settle(k as u8 + 1));
    }
    v
}

impl PackJob {
    pub(super) fn run(mut self, control: &PackControl<'_>, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
        let start = Instant::now();
        let o = self.options.clone();
        let sequence = phases(&o);
        while self.phases.len() < sequence.len() {
            let phase = sequence[self.phases.len()];
            let (paused, seconds) = match self.paused.take() {
                Some((p, s)) => (Some(p), s),
                None => (None, 0.0),
            };
            let end = match phase {
                PackPhase::Placement => {
                    let t = Instant::now();
                    let (position, tries) = place(&o, progress)?;
                    let n = position.len();
                    self.state = State { position, velocity: vec![[0.0; 3]; n], spin: vec![[0.0; 3]; n] };
                    PhaseEnd::Done(PhaseReport {
                        phase,
                        youngs_modulus: 0.0,
                        friction: 0.0,
                        restitution: 0.0,
                        steps: tries,
                        dt: 0.0,
                        simulated_time: 0.0,
                        seconds: t.elapsed().as_secs_f64(),
                        residual: 0.0,
                        target: 0.0,
                        max_unbalanced_force: f64::NAN,
                        max_speed: 0.0,
                    })
                }
                PackPhase::Separation(stage) => {
                    let sweeps = match paused {
                        Some(Paused::Separation(s)) => Some(s),
                        _ => None,
                    };
                    separate(&o, stage, &mut self.state, sweeps, seconds, control, progress)?
                }
                _ => {
                    let world = match paused {
                        Some(Paused::Settle(w)) => Some(w),
                        _ => None,
                    };
                    settle(&o, &settle_phase(&o, phase), &mut self.state, world, seconds, control, progress)?
                }
            };
            let halt = match end {
                PhaseEnd::Done(report) => {
                    self.phases.push(report);
                    control.interrupted() && self.phases.len() < sequence.len()
                }
                PhaseEnd::Paused(p, seconds, halt) => {
                    self.paused = Some((p, seconds));
                    halt
                }
            };
            if let Some(path) = control.checkpoint.filter(|_| halt || control.checkpoint_every.is_some()) {
                if self.phases.len() < sequence.len() {
                    crate::checkpoint::write_bytes(path, &self.to_bytes(self.seconds_before + start.elapsed().as_secs_f64()))?;
                }
                if halt {
                    let at = match &self.paused {
                        Some((Paused::Settle(w), _)) => format!("{phase} at step {}", w.steps()),
                        Some((Paused::Separation(s), _)) => format!("{phase} at sweep {}", s.sweeps),
                        None => format!("after the {phase}"),
                    };
                    return Err(PackError::Halted { at, checkpoint: path.to_path_buf() });
                }
            }
        }
        let o = &self.options;
        let n = self.state.position.len();
        // The last settling's end: kinetic energy, largest speed, largest unbalanced force.
        let last = self.phases.last().map_or((0.0, 0.0, 0.0), |r| (r.residual, r.max_speed, r.max_unbalanced_force));
        let (kinetic_energy, max_speed, unbalanced_force) = last;
        let radii = vec![o.radius; n];
        let m = measure(&self.state.position, &radii, o.container_radius, o.density);
        let report = PackReport {
            count: n,
            mass: m.mass,
            max_overlap_over_radius: m.max_pair_overlap.max(m.max_wall_overlap) / o.radius,
            max_pair_overlap_over_radius: m.max_pair_overlap / o.radius,
            max_wall_overlap_over_radius: m.max_wall_overlap / o.radius,
            contacts: m.contacts,
            kinetic_energy,
            kinetic_threshold: o.kinetic_ratio * o.reference_energy(),
            reference_energy: o.reference_energy(),
            max_speed,
            max_unbalanced_force: unbalanced_force,
            fill_height: m.fill_height,
            top_height: m.top_height,
            volume_fraction: m.volume_fraction,
            bulk_fraction: m.bulk_fraction,
            core_fraction: m.core_fraction,
            phases: self.phases,
            seconds: self.seconds_before + start.elapsed().as_secs_f64(),
        };
        Ok(Packing { positions: self.state.position, radii, options: self.options, report })
    }

    /// The checkpoint of the pack: kind, options (their hash is the fingerprint), output,
    /// phases done, state, the phase in progress, and `seconds` of wall-clock time so far.
    fn to_bytes(&self, seconds: f64) -> Vec<u8> {
        let mut options = Encoder::default();
        encode_options(&mut options, &self.options);
        let mut e = Encoder::default();
        crate::job::JobKind::Pack.encode(&mut e);
        e.bytes(&options.0);
        e.str(&self.packing.to_string_lossy());
        e.u64(self.phases.len() as u64);
        for r in &self.phases {
            let (code, stage) = match r.phase {
                PackPhase::Placement => (0, 0),
                PackPhase::Pour => (1, 0),
                PackPhase::Freeze => (2, 0),
                PackPhase::Separation(k) => (3, k),
                PackPhase::Settle(k) => (4, k),
            };
            e.u64(code);
            e.u64(u64::from(stage));
            e.u64(r.steps);
            [r.youngs_modulus, r.friction, r.restitution, r.dt, r.simulated_time, r.seconds, r.residual, r.target, r.max_unbalanced_force, r.max_speed]
                .into_iter()
                .for_each(|x| e.f64(x));
        }
        for v in [&self.state.position, &self.state.velocity, &self.state.spin] {
            e.vec3s(v);
        }
        match &self.paused {
            None => e.u64(0),
            Some((Paused::Settle(world), seconds)) => {
                e.u64(1);
                let phase = phases(&self.options)[self.phases.len()];
                let scene = settle_scene(&self.options, &settle_phase(&self.options, phase), &self.state);
                e.bytes(&crate::checkpoint::to_bytes(world, &scene));
                e.f64(*seconds);
            }
            Some((Paused::Separation(s), seconds)) => {
                e.u64(2);
                e.u32s(&s.pairs.iter().map(|p| p.0).collect::<Vec<_>>());
                e.u32s(&s.pairs.iter().map(|p| p.1).collect::<Vec<_>>());
                e.f64s(&s.moved);
                e.bool(s.rebuild);
                e.u64(s.sweeps);
                e.f64(*seconds);
            }
        }
        e.f64(seconds);
        crate::checkpoint::seal(fnv1a(&options.0), &e.0, &[])
    }

    /// The pack of `options` in the progress `d` holds (what [`PackJob::to_bytes`] wrote
    /// after the options).
    pub(super) fn decode(options: PackOptions, d: &mut Decoder<'_>) -> Result<PackJob, String> {
        let packing = PathBuf::from(d.str()?);
        let sequence = phases(&options);
        let done = d.count(13 * 8)?;
        if done >= sequence.len() {
            return Err(format!("{done} phases done of {}: nothing to resume", sequence.len()));
        }
        let mut reports = Vec::with_capacity(done);
        for expected in &sequence[..done] {
            let (code, stage, steps) = (d.u64()?, d.u64()?, d.u64()?);
            let phase = match (code, u8::try_from(stage)) {
                (0, Ok(0)) => PackPhase::Placement,
                (1, Ok(0)) => PackPhase::Pour,
                (2, Ok(0)) => PackPhase::Freeze,
                (3, Ok(k)) => PackPhase::Separation(k),
                (4, Ok(k)) => PackPhase::Settle(k),
                _ => return Err(format!("unknown phase {code}/{stage}")),
            };
            if phase != *expected {
                return Err(format!("phase {phase} where {expected} was due"));
            }
            let [youngs_modulus, friction, restitution, dt, simulated_time, seconds, residual, target, max_unbalanced_force, max_speed] =
                [d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?];
            reports.push(PhaseReport { phase, youngs_modulus, friction, restitution, steps, dt, simulated_time, seconds, residual, target, max_unbalanced_force, max_speed });
        }
        let state = State { position: d.vec3s()?, velocity: d.vec3s()?, spin: d.vec3s()? };
        let n = if done == 0 { 0 } else { options.count };
        let finite = |v: &[[f64; 3]]| v.iter().flatten().all(|x| x.is_finite());
        if state.position.len() != n || state.velocity.len() != n || state.spin.len() != n {
            return Err(format!("the state holds {} balls, the pack has {n}", state.position.len()));
        }
        if !(finite(&state.position) && finite(&state.velocity) && finite(&state.spin)) {
            return Err("the state holds a non-finite number".into());
        }
        let phase = sequence[done];
        let paused = match d.u64()? {
            0 => None,
            1 if matches!(phase, PackPhase::Pour | PackPhase::Freeze | PackPhase::Settle(_)) => {
                let bytes = d.bytes()?;
                let scene = settle_scene(&options, &settle_phase(&options, phase), &state);
                let world_options = WorldOptions { threads: options.threads, energy_ledger: false, ..WorldOptions::default() };
                let world = crate::checkpoint::from_bytes(bytes, &scene, world_options, Path::new("the phase's world")).map_err(|e| e.to_string())?;
                Some((Paused::Settle(Box::new(world)), d.f64()?))
            }
            2 if matches!(phase, PackPhase::Separation(_)) => {
                let (first, second, moved) = (d.u32s()?, d.u32s()?, d.f64s()?);
                if first.len() != second.len() || moved.len() != n || first.iter().chain(&second).any(|&k| k as usize >= n) {
                    return Err("the separation's pairs or displacements do not match the balls".into());
                }
                let sweeps = Sweeps { pairs: first.into_iter().zip(second).collect(), moved, rebuild: d.bool()?, sweeps: d.u64()? };
                Some((Paused::Separation(sweeps), d.f64()?))
            }
            k => return Err(format!("in-phase state {k} for the phase {phase}")),
        };
        let seconds_before = d.f64()?;
        Ok(PackJob { options, packing, phases: reports, state, paused, seconds_before })
    }
}
