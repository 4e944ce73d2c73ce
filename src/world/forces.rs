//! The force stage of a step: which listed candidates wake (their horizon reached), the pair
//! stage over them ([`PairStage`]), the accumulation into the particles, the wall contacts and
//! a user's body force.

use granula_kernels::horizon;
use granula_kernels::particles::Particles;
use granula_kernels::reference::{self, WallBody};
use granula_kernels::stage::{LawTable, PairForces, StageTally};
use granula_kernels::vec3::Vec3;

use super::horizons::{Frames, HorizonUpdate, Horizons};
use super::pair_stage::{PairJob, PairStage};
use super::{run, BodyForce, BodyState, CHUNK};
use crate::neighbour::ContactList;
use crate::team::{share, Disjoint, Team};

/// The force stage and its scratch.
#[derive(Clone, Debug)]
pub(crate) struct Forces {
    /// Candidates the horizons woke at the last force evaluation: indices into the list and
    /// their slots (as many leading entries of each as `awake_forces` holds: the buffers keep
    /// the list's length, since the horizon test writes into them chunk by chunk before they
    /// are compacted). Their springs stay in the list, which the pair stage updates in place,
    /// so the list holds every current spring at all times.
    pub(crate) awake: Vec<u32>,
    pub(crate) awake_first: Vec<u32>,
    pub(crate) awake_second: Vec<u32>,
    /// The awake candidates' forces.
    pub(crate) awake_forces: PairForces,
    /// Where each member's chunks wrote the candidates they woke (a run from the start of
    /// the member's share of the list).
    member_woken: Vec<std::ops::Range<usize>>,
    /// Whether the horizons decide which candidates wake (otherwise all do).
    use_horizons: bool,
    /// The pair stage, chosen when the world was built.
    stage: Box<dyn PairStage>,
    /// Tallies of the last evaluation's pair and wall contacts.
    pub(crate) pair_tally: StageTally,
    pub(crate) wall_tally: StageTally,
    /// Force of the particles on each wall part, N.
    pub(crate) wall_force: Vec<Vec3>,
    /// The wall candidates' forces, in the wall list's order.
    pub(crate) wall_contact_forces: PairForces,
}

impl Forces {
    /// The stage for walls of `parts` parts in all, with `stage` as its pair stage.
    pub(crate) fn new(stage: Box<dyn PairStage>, use_horizons: bool, parts: usize) -> Forces {
        Forces {
            awake: Vec::new(),
            awake_first: Vec::new(),
            awake_second: Vec::new(),
            awake_forces: PairForces::default(),
            member_woken: Vec::new(),
            use_horizons,
            stage,
            pair_tally: StageTally::default(),
            wall_tally: StageTally::default(),
            wall_force: vec![[0.0; 3]; parts],
            wall_contact_forces: PairForces::default(),
        }
    }

    /// The slots of the awake candidates: the leading entries of `awake_first` and
    /// `awake_second`, as many as `awake_forces` holds.
    pub(crate) fn awake_slots(&self) -> (&[u32], &[u32]) {
        let n = self.awake_forces.in_contact.len();
        (&self.awake_first[..n], &self.awake_second[..n])
    }

    /// Empties the awake set and its forces and the wall contacts' forces: their entries are
    /// stale once the lists are rebuilt or replaced.
    pub(crate) fn forget_awake(&mut self) {
        self.awake_forces.resize(0);
        self.wall_contact_forces.resize(0);
    }

    /// Which candidates of `pairs` wake (only those whose horizon has been reached can touch:
    /// `granula_kernels::horizon`; the others keep zero force and a zero spring), per chunk of
    /// the list; returns how many. The test writes each woken candidate's slots beside its
    /// list index, while the list's slots are in registers: the pair stage does not read the
    /// list again for them. Each member writes its chunks' woken candidates one after the
    /// other from the start of its share of the list (a chunk's output starts at or before
    /// the chunk itself, so within the share), and the members' runs are then moved
    /// together: with one thread nothing is moved.
    pub(crate) fn wake(&mut self, pairs: &ContactList, horizons: &Horizons, frames: Frames<'_>, team: Option<&Team>) -> usize {
        let members = team.map_or(1, Team::threads);
        let len = pairs.len();
        let chunks = len.div_ceil(CHUNK);
        for column in [&mut self.awake, &mut self.awake_first, &mut self.awake_second] {
            if column.len() < len {
                column.resize(len, 0);
            }
        }
        self.member_woken.clear();
        self.member_woken.resize(members, 0..0);
        {
            let (awake, awake_first, awake_second) = (Disjoint::new(&mut self.awake[..len]), Disjoint::new(&mut self.awake_first[..len]), Disjoint::new(&mut self.awake_second[..len]));
            let runs = Disjoint::new(&mut self.member_woken);
            let (travel, stored) = (&horizons.travel, &horizons.horizons);
            let use_horizons = self.use_horizons;
            run(team, &|t| {
                let mine = share(chunks, members, t, 1);
                let start = (mine.start * CHUNK).min(len);
                let mut end = start;
                for c in mine {
                    let r = c * CHUNK..((c + 1) * CHUNK).min(len);
                    let at = end..end + r.len();
                    // SAFETY: `at` lies in this member's share of the list (`end ≤ r.start`),
                    // disjoint from the other members' shares; the slices of one chunk are
                    // dropped before the next chunk's are taken.
                    let mut out = unsafe { horizon::Woken { index: awake.range(at.clone()), first: awake_first.range(at.clone()), second: awake_second.range(at) } };
                    let (list_first, list_second) = (&pairs.first[r.clone()], &pairs.second[r.clone()]);
                    let count = if use_horizons {
                        horizon::wake_into(travel, list_first, list_second, &stored[r.clone()], &frames.speeds[r.clone()], frames.time, &mut out)
                    } else {
                        out.first.copy_from_slice(list_first);
                        out.second.copy_from_slice(list_second);
                        r.len()
                    };
                    for (a, k) in out.index[..count].iter_mut().zip(0u32..) {
                        *a = if use_horizons { *a + r.start as u32 } else { r.start as u32 + k };
                    }
                    end += count;
                }
                // SAFETY: each member writes its own entry.
                let slot = unsafe { runs.range(t..t + 1) };
                slot[0] = start..end;
            });
        }
        let mut n_awake = 0;
        for run in &self.member_woken {
            if run.start != n_awake {
                for column in [&mut self.awake, &mut self.awake_first, &mut self.awake_second] {
                    column.copy_within(run.clone(), n_awake);
                }
            }
            n_awake += run.len();
        }
        self.awake_forces.resize(n_awake);
        n_awake
    }

    /// The pair stage over the `n_awake` candidates [`Forces::wake`] woke: their forces, their
    /// springs in `pairs` and their horizons in `horizons`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pair_forces(&mut self, p: &Particles, laws: &LawTable, pairs: &mut ContactList, horizons: &mut Horizons, dt: f64, spring_dt: f64, team: Option<&Team>) {
        let n_awake = self.awake_forces.in_contact.len();
        let len = pairs.len();
        let frames = Frames { speeds: &horizons.frame_speeds, time: horizon::frame_time(horizons.steps_since_build, dt) };
        let job = PairJob {
            particles: p,
            laws,
            awake: &self.awake[..n_awake],
            first: &self.awake_first[..n_awake],
            second: &self.awake_second[..n_awake],
            histories: &mut pairs.springs[..len],
            horizons: Some(HorizonUpdate { horizons: &mut horizons.horizons[..len], travel: &horizons.travel, frames }),
            spring_dt,
            out: &mut self.awake_forces,
            team,
        };
        self.pair_tally = self.stage.contact_forces(job);
    }

    /// The awake candidates' forces summed into the particles ([`PairStage::accumulate`]).
    pub(crate) fn accumulate(&mut self, p: &mut Particles, team: Option<&Team>) {
        let n_awake = self.awake_forces.in_contact.len();
        let (first, second) = (&self.awake_first[..n_awake], &self.awake_second[..n_awake]);
        self.stage.accumulate(p, first, second, &self.awake_forces, team);
    }

    /// The wall contacts of the candidates `list`, added to the particles' forces, and their
    /// opposite on the walls' parts ([`reference::wall_forces`]).
    pub(crate) fn wall_forces(&mut self, p: &mut Particles, list: &mut ContactList, walls: &[WallBody], part_offset: &[usize], laws: &LawTable, spring_dt: f64) {
        self.wall_force.iter_mut().for_each(|f| *f = [0.0; 3]);
        let out = &mut self.wall_contact_forces;
        self.wall_tally = reference::wall_forces(p, &list.first, &list.second, walls, part_offset, laws, &mut list.springs, spring_dt, &mut self.wall_force, out);
    }
}

/// Adds `force(state)` of every particle to its force, particle by particle in slot order.
pub(crate) fn add_body_force(p: &mut Particles, BodyForce(body): &BodyForce, time: f64) {
    for k in 0..p.len() {
        let f = body(BodyState { id: p.id[k], position: p.position(k), velocity: p.velocity(k), mass: p.mass[k], radius: p.radius[k], time });
        p.fx[k] += f[0];
        p.fy[k] += f[1];
        p.fz[k] += f[2];
    }
}
