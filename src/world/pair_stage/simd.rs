//! The SIMD pair stage: Hertz–Mindlin in lanes of `wide` vectors
//! (`granula_kernels::simd`), the world's default.

use granula_kernels::particles::Particles;
use granula_kernels::simd::{self, Candidates, LaneScratch, PairForcesMut, Tally, Variant, Width};
use granula_kernels::stage::{PairForces, StageTally};

use super::{Blocks, PairJob, PairStage, Share, SlotRanges, KERNEL_BLOCK};
use crate::team::{Disjoint, Team};
use crate::world::horizons::{write_back, HorizonUpdate};

/// The SIMD stage, with its scratch: one lane scratch and one accumulation scratch per member
/// of the team, the block schedule and the slot ranges.
#[derive(Clone, Debug)]
pub(crate) struct SimdStage {
    /// The kernel variant (the terms it evaluates), exact for the world's laws.
    variant: Variant,
    /// Lanes per vector.
    width: Width,
    /// Whether the candidates are those the horizons woke (nearly all touching) or the whole
    /// list (a rejection pass first).
    candidates: Candidates,
    /// Whether the tally sums the energies (the ledger needs the tangential dashpot's loss).
    tally: Tally,
    /// Whether every particle has one radius and one mass: the kernel then reads them
    /// splatted (`simd::Spheres::Uniform`; the same results, two columns fewer to gather).
    uniform_spheres: bool,
    lanes: Vec<LaneScratch>,
    sums: Vec<simd::SumScratch>,
    blocks: Blocks,
    ranges: SlotRanges,
}

impl SimdStage {
    /// The stage for `variant` in lanes of `width` on `candidates`, summing as `tally` says.
    pub(crate) fn new(variant: Variant, width: Width, candidates: Candidates, tally: Tally, uniform_spheres: bool) -> SimdStage {
        SimdStage { variant, width, candidates, tally, uniform_spheres, lanes: Vec::new(), sums: Vec::new(), blocks: Blocks::default(), ranges: SlotRanges::default() }
    }
}

impl PairStage for SimdStage {
    fn contact_forces(&mut self, job: PairJob<'_>) -> StageTally {
        let PairJob { particles: p, laws, awake, first, second, histories, horizons, spring_dt, out, team } = job;
        let members = team.map_or(1, Team::threads);
        if self.lanes.len() < members {
            self.lanes.resize(members, LaneScratch::default());
        }
        let (n_awake, len) = (awake.len(), histories.len());
        let list_springs = Disjoint::new(histories);
        let PairForces { in_contact, fx, fy, fz, cx, cy, cz } = out;
        let out = (Disjoint::new(&mut in_contact[..]), [fx, fy, fz, cx, cy, cz].map(|c| Disjoint::new(&mut c[..])));
        let scratch = Disjoint::new(&mut self.lanes[..]);
        let (variant, width, candidates, sums) = (self.variant, self.width, self.candidates, self.tally);
        let horizons = horizons.map(|h| (Disjoint::new(h.horizons), h.travel, h.frames));
        // The check is one pass over two columns per evaluation, where the kernel runs once
        // per block.
        let uniform = if self.uniform_spheres { simd::UniformSpheres::of(p) } else { None };
        let spheres = uniform.map_or(simd::Spheres::Columns(p), simd::Spheres::Uniform);
        let work = |t: usize, share: Share, tallies: &mut [StageTally]| {
            let Share { blocks, awake: a, list } = share;
            // SAFETY (every `range` below): the members' block ranges are disjoint, so are
            // their awake ranges `a`, their list ranges `list`, and `t`.
            let (first, second) = (&first[a.clone()], &second[a.clone()]);
            let in_contact = unsafe { out.0.range(a.clone()) };
            let [fx, fy, fz, cx, cy, cz] = out.1.each_ref().map(|c| unsafe { c.range(a.clone()) });
            let springs_l = unsafe { list_springs.range(list.clone()) };
            let scratch = &mut unsafe { scratch.range(t..t + 1) }[0];
            let mut forces = PairForcesMut::from_columns(&mut *in_contact, fx, fy, fz, cx, cy, cz);
            for (b, tally) in blocks.zip(tallies) {
                let block = b * KERNEL_BLOCK - a.start..((b + 1) * KERNEL_BLOCK).min(n_awake) - a.start;
                let (these, rest) = forces.split_at(block.len());
                forces = rest;
                let springs = simd::ListedSprings::new(springs_l, &awake[a.start + block.start..a.start + block.end], list.start);
                *tally = simd::pair_forces_variant(variant, width, candidates, sums, spheres, &first[block.clone()], &second[block], laws, springs, spring_dt, scratch, these);
            }
            // Back into the list while this member's results are in cache.
            if let Some((horizons, travel, frames)) = &horizons {
                let horizons = unsafe { horizons.range(list.clone()) };
                write_back(&awake[a], list.start, first, second, in_contact, p, HorizonUpdate { horizons, travel, frames: *frames });
            }
        };
        self.blocks.run(awake, len, team, &work)
    }

    fn accumulate(&mut self, p: &mut Particles, first: &[u32], second: &[u32], f: &PairForces, team: Option<&Team>) {
        let members = team.map_or(1, Team::threads);
        if self.sums.len() < members {
            self.sums.resize(members, simd::SumScratch::default());
        }
        let scratch = Disjoint::new(&mut self.sums[..]);
        let serial = |p: &mut Particles| {
            // SAFETY: the one member uses the first scratch.
            simd::scatter_pairs(p, first, second, f, &mut unsafe { scratch.range(0..1) }[0]);
        };
        self.ranges.accumulate(p, first, team, serial, &|t, lo, sums, radius, own| {
            // SAFETY: each member uses its own scratch.
            let scratch = &mut unsafe { scratch.range(t..t + 1) }[0];
            simd::scatter_pairs_range(lo, sums, radius, first, second, f, own, scratch);
        });
    }

    fn boxed_clone(&self) -> Box<dyn PairStage> {
        Box::new(self.clone())
    }
}
