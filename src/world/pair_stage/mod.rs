//! The pair stage: the contact law over the awake candidates and the accumulation of their
//! forces into the particles, behind one seam ([`PairStage`]) chosen once when the world is
//! built, as OpenMM chooses a platform. Two implementations:
//!
//! * [`ScalarStage`]: any [`ContactModel`], one contact at a time through
//!   `granula_kernels::reference` — the slow, obvious reference that every fast path is
//!   tested against, and the stage of a model without a SIMD path;
//! * [`SimdStage`]: Hertz–Mindlin in lanes (`granula_kernels::simd`).
//!
//! Both split the work over the same team of threads in blocks of [`KERNEL_BLOCK`] awake
//! candidates and sum each block's tally in a fixed tree, and both accumulate over slot
//! ranges whose sums do not depend on the cut: no bit depends on the thread count, and the
//! two stages give the same forces, levers and springs (`tests/simd.rs`).

mod scalar;
mod simd;

pub(crate) use scalar::ScalarStage;
pub(crate) use simd::SimdStage;

use std::time::Instant;

use granula_kernels::contact::ContactModel;
use granula_kernels::hertz_mindlin::PairLaw;
use granula_kernels::particles::Particles;
use granula_kernels::stage::{ForceSums, LawTable, PairForces, StageTally};

use super::horizons::HorizonUpdate;
use crate::team::{Balance, Disjoint, Team};

/// Awake candidates per block of the contact stage: the blocks are the tasks of the threads,
/// and their tallies are added in a fixed tree over the blocks.
pub(crate) const KERNEL_BLOCK: usize = 256;

/// One force evaluation's work for a pair stage.
#[derive(Debug)]
pub(crate) struct PairJob<'a, M: ContactModel = PairLaw> {
    /// The particles (positions at the new step, velocities at the half step).
    pub(crate) particles: &'a Particles,
    /// The law of every two materials.
    pub(crate) laws: &'a LawTable<M>,
    /// The awake candidates: their indices in the list (ascending) and their slots.
    pub(crate) awake: &'a [u32],
    /// First slot of each awake candidate.
    pub(crate) first: &'a [u32],
    /// Second slot of each awake candidate.
    pub(crate) second: &'a [u32],
    /// The history of every listed candidate, in list order: an awake candidate's is
    /// updated in place.
    pub(crate) histories: &'a mut [M::History],
    /// The list's horizons to write the awake candidates' new ones into, whole (`None`: not
    /// kept).
    pub(crate) horizons: Option<HorizonUpdate<'a>>,
    /// Time over which the histories advance, s (0 at set-up).
    pub(crate) spring_dt: f64,
    /// The awake candidates' results, `awake.len()` long.
    pub(crate) out: &'a mut PairForces,
    /// The threads (`None`: one).
    pub(crate) team: Option<&'a Team>,
}

/// A pair stage: the contact law over a force evaluation's awake candidates, then their
/// forces summed into the particles. Chosen once per world ([`super::WorldOptions::kernel`]).
pub(crate) trait PairStage: Send + Sync + std::fmt::Debug {
    /// The forces, levers and `in_contact` of the job's awake candidates into `job.out`,
    /// their histories updated in the list and, for those found apart, their horizons; the
    /// contact count and energy sums.
    fn contact_forces(&mut self, job: PairJob<'_>) -> StageTally;

    /// Sets every particle's force and torque to the sum of the forces `f` of the candidates
    /// `(first[k], second[k])` (sorted by first slot), in the order of the serial pass.
    fn accumulate(&mut self, p: &mut Particles, first: &[u32], second: &[u32], f: &PairForces, team: Option<&Team>);

    /// A copy of the stage (a world is `Clone`).
    fn boxed_clone(&self) -> Box<dyn PairStage>;
}

impl Clone for Box<dyn PairStage> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// The block schedule both stages share: each member takes a run of whole blocks
/// ([`Balance::cut`], following the members' last times), the awake candidates `a` of
/// those blocks and the range of the list they lie in.
#[derive(Clone, Debug, Default)]
pub(crate) struct Blocks {
    /// The members' shares of the blocks, following their times.
    balance: Balance,
    /// Each member's time in the last evaluation, s.
    member_seconds: Vec<f64>,
    /// Tally of each block.
    tallies: Vec<StageTally>,
}

/// What a member's share of the blocks is: its blocks, its awake candidates and their list
/// range.
#[derive(Clone, Debug)]
pub(crate) struct Share {
    /// Block indices.
    pub(crate) blocks: std::ops::Range<usize>,
    /// Indices into the awake candidates.
    pub(crate) awake: std::ops::Range<usize>,
    /// Indices into the list.
    pub(crate) list: std::ops::Range<usize>,
}

impl Blocks {
    /// Runs `work(t, share, tallies)` for every member `t` of `team` on its share of the
    /// blocks of `awake` (list indices of a list of `len`), timing each member, and returns
    /// the blocks' tallies summed in a fixed tree.
    pub(crate) fn run(&mut self, awake: &[u32], len: usize, team: Option<&Team>, work: &(dyn Fn(usize, Share, &mut [StageTally]) + Sync)) -> StageTally {
        let members = team.map_or(1, Team::threads);
        let n_awake = awake.len();
        let blocks = n_awake.div_ceil(KERNEL_BLOCK);
        self.tallies.clear();
        self.tallies.resize(blocks, StageTally::default());
        self.member_seconds.clear();
        self.member_seconds.resize(members, 0.0);
        {
            let tallies = Disjoint::new(&mut self.tallies[..]);
            let seconds = Disjoint::new(&mut self.member_seconds[..]);
            let balance = &self.balance;
            let stage = |t: usize| {
                let clock = Instant::now();
                let mine = balance.cut(blocks, members, t, 1);
                let a = (mine.start * KERNEL_BLOCK).min(n_awake)..(mine.end * KERNEL_BLOCK).min(n_awake);
                let list = list_cut(awake, len, a.start)..list_cut(awake, len, a.end);
                // SAFETY: the members' block ranges are disjoint, and so is `t`.
                let tallies = unsafe { tallies.range(mine.clone()) };
                work(t, Share { blocks: mine, awake: a, list }, tallies);
                let slot = unsafe { seconds.range(t..t + 1) };
                slot[0] = clock.elapsed().as_secs_f64();
            };
            super::run(team, &stage);
        }
        self.balance.update(&self.member_seconds);
        tree_sum(&self.tallies)
    }
}

/// The slot ranges of the accumulation, one per member, cut where the members' shares of
/// the pairs start (following their times: no sum depends on the cut).
#[derive(Clone, Debug, Default)]
pub(crate) struct SlotRanges {
    balance: Balance,
    starts: Vec<usize>,
    member_seconds: Vec<f64>,
}

/// Sums the pair forces of one slot range: `(t, lo, sums, radius, own)` for member `t`, the
/// slots `lo .. lo + sums.fx.len()` with their radii, `own` the first pair whose first slot
/// is `≥ lo` (the arguments of `scatter_pairs_range`).
pub(crate) type RangeSum<'s> = dyn Fn(usize, usize, ForceSums<'_>, &[f64], usize) + Sync + 's;

impl SlotRanges {
    /// The accumulation of the forces of the pairs with first slots `first` into `p`: with
    /// one thread `serial(p)`, otherwise the slots split into one range per member, each
    /// summed by `sum`.
    pub(crate) fn accumulate(&mut self, p: &mut Particles, first: &[u32], team: Option<&Team>, serial: impl FnOnce(&mut Particles), sum: &RangeSum<'_>) {
        let n = p.len();
        let Some(team) = team else {
            serial(p);
            return;
        };
        let members = team.threads();
        let starts = &mut self.starts;
        starts.clear();
        starts.push(0);
        for t in 1..members {
            if let Some(&slot) = first.get(self.balance.cut(first.len(), members, t, 1).start) {
                let slot = slot as usize;
                if slot > *starts.last().unwrap_or(&0) && slot < n {
                    starts.push(slot);
                }
            }
        }
        starts.push(n);
        let starts = &*starts;
        let Particles { fx, fy, fz, tx, ty, tz, radius, .. } = p;
        let sums = [fx, fy, fz, tx, ty, tz].map(|c| Disjoint::new(&mut c[..n]));
        let radius = &radius[..n];
        self.member_seconds.clear();
        self.member_seconds.resize(members, 0.0);
        let seconds = Disjoint::new(&mut self.member_seconds[..]);
        team.broadcast(&|t| {
            let clock = Instant::now();
            let Some(&lo) = starts.get(t).filter(|_| t + 1 < starts.len()) else {
                return;
            };
            let r = lo..starts[t + 1];
            // SAFETY: the ranges between consecutive starts are disjoint.
            let [fx, fy, fz, tx, ty, tz] = sums.each_ref().map(|c| unsafe { c.range(r.clone()) });
            let own = first.partition_point(|&i| (i as usize) < lo);
            sum(t, lo, ForceSums { fx, fy, fz, tx, ty, tz }, &radius[r], own);
            // SAFETY: each member writes its own entry.
            let slot = unsafe { seconds.range(t..t + 1) };
            slot[0] = clock.elapsed().as_secs_f64();
        });
        // A range left empty (equal starts) reports no time and keeps its share.
        if starts.len() == members + 1 {
            self.balance.update(&self.member_seconds);
        }
    }
}

/// Where the list entries of the awake candidates from `awake[a]` on start, for splitting a
/// list of `len` candidates into disjoint ranges along a split of the (ascending) awake
/// indices: 0 at the first split, `len` past the last awake candidate.
fn list_cut(awake: &[u32], len: usize, a: usize) -> usize {
    if a == 0 {
        0
    } else if a >= awake.len() {
        len
    } else {
        awake[a] as usize
    }
}

/// The sum of block tallies in a fixed binary tree (halves of `⌊len/2⌋` and the rest), so
/// that the energy sums do not depend on which thread computed which block.
fn tree_sum(tallies: &[StageTally]) -> StageTally {
    match tallies.len() {
        0 => StageTally::default(),
        1 => tallies[0],
        len => tree_sum(&tallies[..len / 2]).plus(&tree_sum(&tallies[len / 2..])),
    }
}
