//! Where the contact pass reads and writes the tangential springs: one per candidate, in the
//! candidates' order, or in a longer table (a neighbour list's) at the candidates' own
//! positions. Both give the kernel the same springs, hence the same bits.

use super::lanes::per_lane;
use crate::vec3::Vec3;

/// The tangential springs of a contact stage's candidates, updated in place.
#[derive(Debug)]
pub enum SpringsMut<'a> {
    /// `springs[k]` is candidate `k`'s spring.
    InOrder(&'a mut [Vec3]),
    /// Candidate `k`'s spring is an entry of a longer table: [`ListedSprings`].
    Listed(ListedSprings<'a>),
}

impl<'a> From<&'a mut [Vec3]> for SpringsMut<'a> {
    fn from(springs: &'a mut [Vec3]) -> Self {
        SpringsMut::InOrder(springs)
    }
}

impl<'a> From<&'a mut Vec<Vec3>> for SpringsMut<'a> {
    fn from(springs: &'a mut Vec<Vec3>) -> Self {
        SpringsMut::InOrder(springs)
    }
}

impl<'a, const M: usize> From<&'a mut [Vec3; M]> for SpringsMut<'a> {
    fn from(springs: &'a mut [Vec3; M]) -> Self {
        SpringsMut::InOrder(springs)
    }
}

impl<'a> From<ListedSprings<'a>> for SpringsMut<'a> {
    fn from(springs: ListedSprings<'a>) -> Self {
        SpringsMut::Listed(springs)
    }
}

/// Candidate `k`'s spring at `table[slots[k] − offset]`: a stage that evaluates a selection of
/// a neighbour list's candidates (`slots`, their list positions; `offset`, where `table`
/// starts in the list) updates the list's own springs, without gathering them into the
/// selection's order and writing them back.
#[derive(Debug)]
pub struct ListedSprings<'a> {
    table: &'a mut [Vec3],
    slots: &'a [u32],
    offset: usize,
}

impl<'a> ListedSprings<'a> {
    /// The springs `table[slots[k] − offset]`; panics unless the slots increase strictly
    /// (each candidate has its own spring) and lie in `offset .. offset + table.len()`.
    pub fn new(table: &'a mut [Vec3], slots: &'a [u32], offset: usize) -> Self {
        // Without an early exit, so that the check vectorises (it reads every candidate's slot).
        let later = slots.get(1..).unwrap_or(&[]);
        let increasing = slots.iter().zip(later).fold(true, |ok, (a, b)| ok & (a < b));
        assert!(increasing, "spring slots do not increase strictly");
        if let (Some(&lo), Some(&hi)) = (slots.first(), slots.last()) {
            let inside = |s: u32| (s as usize).checked_sub(offset).is_some_and(|e| e < table.len());
            assert!(inside(lo) && inside(hi), "spring slots {lo}..={hi} outside the table's {offset}..{}", offset + table.len());
        }
        ListedSprings { table, slots, offset }
    }
}

/// The springs as the contact pass reads and writes them, candidate by candidate.
pub(super) trait SpringStore {
    /// Number of candidates.
    fn len(&self) -> usize;

    /// Candidate `k`'s spring.
    fn get(&self, k: usize) -> Vec3;

    /// Sets candidate `k`'s spring.
    fn set(&mut self, k: usize, spring: Vec3);

    /// The springs of the candidates `k0 .. k0 + N`.
    #[inline(always)]
    fn run<const N: usize>(&self, k0: usize) -> [Vec3; N] {
        per_lane(|l| self.get(k0 + l))
    }

    /// Sets the springs of the candidates `k0 .. k0 + N`.
    #[inline(always)]
    fn set_run<const N: usize>(&mut self, k0: usize, springs: [Vec3; N]) {
        for (l, s) in springs.into_iter().enumerate() {
            self.set(k0 + l, s);
        }
    }

    /// Zeroes the springs of the candidates `k0 .. k0 + N`, writing only if one is not
    /// zero already (a sparse packing's zero springs are not rewritten).
    #[inline(always)]
    fn clear_run<const N: usize>(&mut self, k0: usize) {
        for k in k0..k0 + N {
            if self.get(k) != [0.0; 3] {
                self.set(k, [0.0; 3]);
            }
        }
    }
}

impl SpringStore for [Vec3] {
    #[inline(always)]
    fn len(&self) -> usize {
        <[Vec3]>::len(self)
    }

    #[inline(always)]
    fn get(&self, k: usize) -> Vec3 {
        self[k]
    }

    #[inline(always)]
    fn set(&mut self, k: usize, spring: Vec3) {
        self[k] = spring;
    }

    #[inline(always)]
    fn run<const N: usize>(&self, k0: usize) -> [Vec3; N] {
        let run: &[Vec3; N] = self[k0..k0 + N].try_into().unwrap();
        *run
    }

    #[inline(always)]
    fn set_run<const N: usize>(&mut self, k0: usize, springs: [Vec3; N]) {
        self[k0..k0 + N].copy_from_slice(&springs);
    }

    #[inline(always)]
    fn clear_run<const N: usize>(&mut self, k0: usize) {
        let run = &mut self[k0..k0 + N];
        if !super::kernel::all_zero(run.as_flattened()) {
            run.fill([0.0; 3]);
        }
    }
}

impl SpringStore for ListedSprings<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.slots.len()
    }

    #[inline(always)]
    fn get(&self, k: usize) -> Vec3 {
        let e = self.slots[k] as usize - self.offset;
        // SAFETY: the slots increase strictly from one at least `offset` to one below
        // `offset + table.len()` (checked in `new`; `slots` is a shared borrow, unchanged
        // since), so every `slots[k] − offset` is below `table.len()`.
        unsafe { *self.table.get_unchecked(e) }
    }

    #[inline(always)]
    fn set(&mut self, k: usize, spring: Vec3) {
        let e = self.slots[k] as usize - self.offset;
        // SAFETY: as in `get`.
        unsafe { *self.table.get_unchecked_mut(e) = spring }
    }
}
