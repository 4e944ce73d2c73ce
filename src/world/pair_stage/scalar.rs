//! The scalar pair stage: any [`ContactModel`], one contact at a time
//! (`granula_kernels::reference`), on the same threads and blocks as the SIMD stage.

use std::marker::PhantomData;

use granula_kernels::contact::ContactModel;
use granula_kernels::hertz_mindlin::PairLaw;
use granula_kernels::particles::Particles;
use granula_kernels::reference;
use granula_kernels::stage::{PairForces, StageTally};

use super::{Blocks, PairJob, PairStage, Share, SlotRanges, KERNEL_BLOCK};
use crate::team::{Disjoint, Team};
use crate::world::horizons::{write_back, HorizonUpdate};

/// The scalar stage of the model `M`, with its scratch: per member, one block's histories in
/// candidate order and its results; the block schedule and the slot ranges.
#[derive(Clone, Debug)]
pub(crate) struct ScalarStage<M: ContactModel = PairLaw> {
    members: Vec<BlockScratch<M>>,
    blocks: Blocks,
    ranges: SlotRanges,
    model: PhantomData<M>,
}

/// One member's copy of a block: its candidates' histories (gathered from the list and
/// written back) and results.
#[derive(Clone, Debug)]
struct BlockScratch<M: ContactModel> {
    histories: Vec<M::History>,
    out: PairForces,
}

impl<M: ContactModel> Default for BlockScratch<M> {
    fn default() -> Self {
        BlockScratch { histories: Vec::new(), out: PairForces::default() }
    }
}

impl<M: ContactModel> Default for ScalarStage<M> {
    fn default() -> Self {
        ScalarStage { members: Vec::new(), blocks: Blocks::default(), ranges: SlotRanges::default(), model: PhantomData }
    }
}

impl<M: ContactModel> ScalarStage<M> {
    /// [`PairStage::contact_forces`] for any model: each block of awake candidates through
    /// [`reference::pair_forces`], their histories gathered from the list and written back.
    pub(crate) fn contact_forces(&mut self, job: PairJob<'_, M>) -> StageTally {
        let PairJob { particles: p, laws, awake, first, second, histories, horizons, spring_dt, out, team } = job;
        let members = team.map_or(1, Team::threads);
        if self.members.len() < members {
            self.members.resize_with(members, BlockScratch::default);
        }
        let (n_awake, len) = (awake.len(), histories.len());
        let list_histories = Disjoint::new(histories);
        let PairForces { in_contact, fx, fy, fz, cx, cy, cz } = out;
        let out = (Disjoint::new(&mut in_contact[..]), [fx, fy, fz, cx, cy, cz].map(|c| Disjoint::new(&mut c[..])));
        let scratch = Disjoint::new(&mut self.members[..]);
        let horizons = horizons.map(|h| (Disjoint::new(h.horizons), h.travel, h.frames));
        let work = |t: usize, share: Share, tallies: &mut [StageTally]| {
            let Share { blocks, awake: a, list } = share;
            // SAFETY (every `range` below): the members' block ranges are disjoint, so are
            // their awake ranges `a`, their list ranges `list`, and `t`.
            let list_histories = unsafe { list_histories.range(list.clone()) };
            let in_contact = unsafe { out.0.range(a.clone()) };
            let mut columns = out.1.each_ref().map(|c| unsafe { c.range(a.clone()) });
            let BlockScratch { histories, out: block_out } = &mut unsafe { scratch.range(t..t + 1) }[0];
            for (b, tally) in blocks.zip(tallies) {
                let block = b * KERNEL_BLOCK..((b + 1) * KERNEL_BLOCK).min(n_awake);
                let entries = &awake[block.clone()];
                histories.clear();
                histories.extend(entries.iter().map(|&k| list_histories[k as usize - list.start]));
                *tally = reference::pair_forces(p, &first[block.clone()], &second[block.clone()], laws, histories, spring_dt, block_out);
                for (&k, &h) in entries.iter().zip(histories.iter()) {
                    list_histories[k as usize - list.start] = h;
                }
                let at = block.start - a.start..block.end - a.start;
                in_contact[at.clone()].copy_from_slice(&block_out.in_contact);
                let results = [&block_out.fx, &block_out.fy, &block_out.fz, &block_out.cx, &block_out.cy, &block_out.cz];
                for (column, result) in columns.iter_mut().zip(results) {
                    column[at.clone()].copy_from_slice(result);
                }
            }
            if let Some((horizons, travel, frames)) = &horizons {
                let horizons = unsafe { horizons.range(list.clone()) };
                write_back(&awake[a.clone()], list.start, &first[a.clone()], &second[a], in_contact, p, HorizonUpdate { horizons, travel, frames: *frames });
            }
        };
        self.blocks.run(awake, len, team, &work)
    }

    /// [`PairStage::accumulate`] through [`reference::scatter_pairs_range`].
    pub(crate) fn accumulate(&mut self, p: &mut Particles, first: &[u32], second: &[u32], f: &PairForces, team: Option<&Team>) {
        let serial = |p: &mut Particles| reference::scatter_pairs(p, first, second, f);
        self.ranges.accumulate(p, first, team, serial, &|_, lo, sums, radius, own| reference::scatter_pairs_range(lo, sums, radius, first, second, f, own));
    }
}

impl PairStage for ScalarStage<PairLaw> {
    fn contact_forces(&mut self, job: PairJob<'_>) -> StageTally {
        ScalarStage::contact_forces(self, job)
    }

    fn accumulate(&mut self, p: &mut Particles, first: &[u32], second: &[u32], f: &PairForces, team: Option<&Team>) {
        ScalarStage::accumulate(self, p, first, second, f, team)
    }

    fn boxed_clone(&self) -> Box<dyn PairStage> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    //! A second contact model through the [`ContactModel`] trait and the scalar stage: a
    //! linear spring–dashpot with a Coulomb-capped tangential spring and a count of the
    //! contact's steps in its history. Its forces, histories, tallies and accumulated sums
    //! are the same bits on one thread and on two.

    use super::*;
    use crate::neighbour::{CellSearch, Spheres};
    use granula_kernels::contact::{ContactForce, ContactKinematics};
    use granula_kernels::particles::ParticleInit;
    use granula_kernels::stage::LawTable;
    use granula_kernels::vec3::{add, dot, norm2, scale, sub, Vec3};

    /// `F_n = max(k δ − c v_n, 0)`, `F_t = −k_t ξ` capped at `μ F_n` (the spring reset to the
    /// cap); the history is the spring and the steps the contact has lasted.
    #[derive(Clone, Copy, Debug)]
    struct LinearSpring {
        stiffness: f64,
        damping: f64,
        friction: f64,
    }

    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    struct LinearHistory {
        spring: Vec3,
        steps: u32,
    }

    impl ContactModel for LinearSpring {
        type History = LinearHistory;

        fn force(&self, c: &ContactKinematics, h: &mut LinearHistory, dt: f64) -> ContactForce {
            let v_n = dot(c.relative_velocity, c.normal);
            let f_n = (self.stiffness * c.overlap - self.damping * v_n).max(0.0);
            let v_t = sub(c.relative_velocity, scale(c.normal, v_n));
            let k_t = 2.0 / 7.0 * self.stiffness;
            let spring = add(sub(h.spring, scale(c.normal, dot(h.spring, c.normal))), scale(v_t, dt));
            let (mut f_t, limit) = (scale(spring, -k_t), self.friction * f_n);
            let sliding = norm2(f_t) > limit * limit;
            if sliding {
                f_t = scale(f_t, limit / norm2(f_t).sqrt());
            }
            *h = LinearHistory { spring: if sliding { scale(f_t, -1.0 / k_t) } else { spring }, steps: h.steps + 1 };
            let (normal_energy, spring_energy) = self.elastic_energy(c.radius, c.overlap, h);
            ContactForce { force: add(scale(c.normal, f_n), f_t), tangential: f_t, normal: f_n, normal_energy, spring_energy, tangential_damping_loss: 0.0, sliding }
        }

        fn elastic_energy(&self, _radius: f64, overlap: f64, h: &LinearHistory) -> (f64, f64) {
            (0.5 * self.stiffness * overlap * overlap, 0.5 * 2.0 / 7.0 * self.stiffness * norm2(h.spring))
        }

        fn elastic_normal_force(&self, _radius: f64, overlap: f64) -> f64 {
            self.stiffness * overlap
        }

        fn friction(&self) -> Option<f64> {
            Some(self.friction)
        }
    }

    /// A jittered cubic block of `side³` balls of radius 1 mm, 1 % overlapping their
    /// neighbours, moving and spinning at random (a fixed xorshift sequence).
    fn packed_block(side: usize) -> Particles {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particles::default();
        for k in 0..side * side * side {
            let (a, b, c) = (k % side, k / side % side, k / (side * side));
            let position = [a, b, c].map(|i| i as f64 * 1.98e-3);
            let position = [position[0] + 2e-5 * random(), position[1] + 2e-5 * random(), position[2] + 2e-5 * random()];
            let velocity = [random(), random(), random()];
            let angular_velocity = [1e3 * random(), 1e3 * random(), 1e3 * random()];
            p.push(ParticleInit { position, velocity, angular_velocity, radius: 1e-3, mass: 3.3e-5, material: (k % 2) as u16 });
        }
        p
    }

    /// What one force evaluation left: the results, the histories, the tally and the
    /// accumulated force and torque columns.
    type Evaluation = (PairForces, Vec<LinearHistory>, StageTally, [Vec<f64>; 6]);

    /// Three force evaluations of the linear model over a block's candidates on `threads`
    /// threads.
    fn run(threads: usize) -> Vec<Evaluation> {
        let mut p = packed_block(12);
        let (mut first, mut second, mut keys) = (Vec::new(), Vec::new(), Vec::new());
        CellSearch::default().find(Spheres::of(&p), 0.0, &mut first, &mut second, &mut keys);
        let awake: Vec<u32> = (0..first.len() as u32).collect();
        let model = |friction| LinearSpring { stiffness: 2e5, damping: 0.5, friction };
        let laws = LawTable { materials: 2, laws: vec![model(0.3), model(0.5), model(0.5), model(0.1)] };
        let team = (threads > 1).then(|| Team::new(threads));
        let mut stage = ScalarStage::<LinearSpring>::default();
        let mut histories = vec![LinearHistory::default(); first.len()];
        let mut steps = Vec::new();
        for _ in 0..3 {
            let mut out = PairForces::default();
            out.resize(awake.len());
            let job = PairJob { particles: &p, laws: &laws, awake: &awake, first: &first, second: &second, histories: &mut histories, horizons: None, spring_dt: 1e-7, out: &mut out, team: team.as_ref() };
            let tally = stage.contact_forces(job);
            stage.accumulate(&mut p, &first, &second, &out, team.as_ref());
            steps.push((out, histories.clone(), tally, [&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz].map(|c| c.clone())));
        }
        steps
    }

    #[test]
    fn a_second_model_gives_the_same_bits_on_one_and_two_threads() {
        let (one, two) = (run(1), run(2));
        let (out, histories, tally, sums) = &one[2];
        // The block holds more than one kernel block of contacts, some of them sliding.
        assert!(tally.contacts > 2 * KERNEL_BLOCK, "{} contacts", tally.contacts);
        assert!(histories.iter().all(|h| h.steps == 3 || h.steps == 0) && histories.iter().any(|h| h.steps == 3));
        assert!(out.in_contact.iter().filter(|&&c| c).count() == tally.contacts);
        assert!(sums[0].iter().any(|&f| f != 0.0) && sums[3].iter().any(|&t| t != 0.0));
        let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.0.in_contact, b.0.in_contact);
            for (x, y) in [(&a.0.fx, &b.0.fx), (&a.0.fy, &b.0.fy), (&a.0.fz, &b.0.fz), (&a.0.cx, &b.0.cx), (&a.0.cy, &b.0.cy), (&a.0.cz, &b.0.cz)] {
                assert_eq!(bits(x), bits(y));
            }
            assert!(a.1.iter().zip(&b.1).all(|(x, y)| x.steps == y.steps && x.spring.map(f64::to_bits) == y.spring.map(f64::to_bits)));
            assert_eq!((a.2.contacts, a.2.normal_energy.to_bits(), a.2.spring_energy.to_bits()), (b.2.contacts, b.2.normal_energy.to_bits(), b.2.spring_energy.to_bits()));
            for (x, y) in a.3.iter().zip(&b.3) {
                assert_eq!(bits(x), bits(y));
            }
        }
    }
}
