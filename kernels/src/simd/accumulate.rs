//! The accumulation of pair forces into particles with each particle's sums in one cache
//! line: [`crate::reference::scatter_pairs_range`]'s sums, bit for bit, for speed.

use wide::f64x4;

use crate::particles::Particles;
use crate::reference::{ForceSums, PairForces};

/// One particle's running sums in one 64-byte line: `[F_x, F_y, F_z, 0]` and the sum of
/// levers `[c_x, c_y, c_z, 0]` (the torque before the factor `R`). A pair then updates two
/// lines, one per sphere, instead of twelve entries of six columns: the second spheres lie
/// anywhere in the slot order, and each of their updates touches one line instead of six.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct SumLine {
    force: f64x4,
    lever: f64x4,
}

/// Working memory of [`scatter_pairs_range`] for one slot range (one per thread): a 64-byte
/// line of force and lever sums per slot, and a bit per slot for the form sparse ranges take.
/// The lines are never cleared in bulk; each form knows which lines hold sums and treats the
/// others as zero. Between calls every bit is clear; nothing is allocated once it has grown
/// to the longest range seen.
#[derive(Clone, Debug, Default)]
pub struct SumScratch {
    lines: Vec<SumLine>,
    touched: Vec<u64>,
}

impl SumScratch {
    /// Whether every bit is clear (as between calls).
    pub fn is_clear(&self) -> bool {
        self.touched.iter().all(|&w| w == 0)
    }

    /// The lines and bit words of a range of `len` slots, grown to it if shorter.
    fn parts(&mut self, len: usize) -> (&mut [SumLine], &mut [u64]) {
        let words = len.div_ceil(64);
        if self.lines.len() < len {
            self.lines.resize(len, SumLine::default());
        }
        if self.touched.len() < words {
            self.touched.resize(words, 0);
        }
        (&mut self.lines[..len], &mut self.touched[..words])
    }
}

/// How [`scatter_pairs_range`] knows which lines hold their slot's sums: a slot's sums before
/// an addition are [`SumLines::take`]n (zero where nothing was added yet), and at the end
/// [`SumLines::write_out`] turns the lines into the force and torque columns.
trait SumLines {
    /// The sums of slot `s` so far (zero if none), after which its line counts as holding
    /// its sums: the caller stores them back.
    ///
    /// # Safety
    /// `s < lines.len()`, and `lines` is the range's (as long as the bits or frontier are for).
    unsafe fn take(&mut self, lines: &mut [SumLine], s: usize) -> SumLine;

    /// Every slot's force and torque (`R` times the lever) into the columns: its line's sums
    /// where it holds them, else `+0` and `0 R` (the reference's for a slot no contact added to).
    fn write_out(self, lines: &[SumLine], sums: ForceSums<'_>, radius: &[f64]);
}

/// A bit per slot, set when a contact adds to it. A clear bit means zero sums whatever the
/// line holds. The line's address is selected by the bit, not branched on, and the zero line
/// is in L1, so the first contact of a slot is a store without a read of its line. The
/// columns of the 64 slots of a word are written first and the touched ones of those 64 over
/// them (not at all where all 64 are touched), so a range where few particles touch (a
/// packing that has broken up) costs little more than writing its columns; but every
/// addition reads and writes the bit's word, which the next contact's slot shares: a chain
/// through memory from one contact to the next.
struct Marked<'a> {
    touched: &'a mut [u64],
}

impl SumLines for Marked<'_> {
    #[inline(always)]
    unsafe fn take(&mut self, lines: &mut [SumLine], s: usize) -> SumLine {
        let zero = SumLine::default();
        // SAFETY: `s < lines.len()` (the caller's guarantee), and there is a word per 64
        // lines.
        let (word, line) = unsafe { (self.touched.get_unchecked_mut(s >> 6), lines.get_unchecked(s) as *const SumLine) };
        let source = if *word >> (s & 63) & 1 != 0 { line } else { &zero };
        *word |= 1u64 << (s & 63);
        // SAFETY: `source` is one of two valid references just taken.
        unsafe { *source }
    }

    fn write_out(self, lines: &[SumLine], sums: ForceSums<'_>, radius: &[f64]) {
        let mut rest = sums;
        for ((bits, lines), radius) in self.touched.iter_mut().zip(lines.chunks(64)).zip(radius.chunks(64)) {
            let (mut word, tail) = rest.split_at(radius.len());
            rest = tail;
            // A word with every slot touched writes each entry once.
            if *bits != u64::MAX {
                write_zeros(&mut word, radius);
            }
            // Then the touched slots, lowest first.
            while *bits != 0 {
                let k = bits.trailing_zeros() as usize;
                *bits &= *bits - 1;
                write_line(&lines[k], &mut word, k, radius[k]);
            }
        }
    }
}

/// A frontier: every slot below `ready` holds its sums in its line, zero if nothing was added
/// to it (but for the first slot of the latest contact, whose sums are held in registers
/// meanwhile), and none above does. A slot at or above the frontier moves it past itself,
/// zeroing the lines it passes. An addition then reads its line unconditionally, with no chain
/// from one contact to the next but through a line two contacts share. In a dense range the
/// frontier passes each line once, just before a contact adds to it (the list is sorted and
/// a slot's partners lie near it), so it costs a store per slot; in a sparse one it zeroes
/// lines no contact reads, which [`Marked`] would not write.
struct Frontier {
    ready: usize,
}

impl SumLines for Frontier {
    #[inline(always)]
    unsafe fn take(&mut self, lines: &mut [SumLine], s: usize) -> SumLine {
        // SAFETY: every slot written or read is at most `s < lines.len()` (the caller's
        // guarantee).
        unsafe {
            while self.ready <= s {
                *lines.get_unchecked_mut(self.ready) = SumLine::default();
                self.ready += 1;
            }
            *lines.get_unchecked(s)
        }
    }

    fn write_out(self, lines: &[SumLine], sums: ForceSums<'_>, radius: &[f64]) {
        let (mut below, mut above) = sums.split_at(self.ready);
        for (k, line) in lines[..self.ready].iter().enumerate() {
            write_line(line, &mut below, k, radius[k]);
        }
        write_zeros(&mut above, &radius[self.ready..]);
    }
}

/// Slot `k`'s force and torque `T = R c` from its line.
#[inline(always)]
fn write_line(line: &SumLine, sums: &mut ForceSums<'_>, k: usize, radius: f64) {
    let ([f0, f1, f2, _], [c0, c1, c2, _]) = (line.force.to_array(), line.lever.to_array());
    (sums.fx[k], sums.fy[k], sums.fz[k]) = (f0, f1, f2);
    (sums.tx[k], sums.ty[k], sums.tz[k]) = (c0 * radius, c1 * radius, c2 * radius);
}

/// The sums of slots no contact added to: force `+0`, torque `0 R` (`+0` for any positive
/// radius), as the reference leaves them.
fn write_zeros(sums: &mut ForceSums<'_>, radius: &[f64]) {
    for c in [&mut *sums.fx, &mut *sums.fy, &mut *sums.fz] {
        c.fill(0.0);
    }
    for c in [&mut *sums.tx, &mut *sums.ty, &mut *sums.tz] {
        for (t, &radius) in c.iter_mut().zip(radius) {
            *t = 0.0 * radius;
        }
    }
}

/// Subtracts `force` from and adds `lever` to the sums of slot `s` (a pair's second sphere).
///
/// # Safety
/// As for [`SumLines::take`].
#[inline(always)]
unsafe fn add_to_second(lines: &mut [SumLine], known: &mut impl SumLines, s: usize, force: f64x4, lever: f64x4) {
    // SAFETY: the caller's guarantee.
    unsafe {
        let line = known.take(lines, s);
        *lines.get_unchecked_mut(s) = SumLine { force: line.force - force, lever: line.lever + lever };
    }
}

/// [`crate::reference::scatter_pairs`] with the sums kept in `scratch`:
/// [`scatter_pairs_range`] over every slot.
pub fn scatter_pairs(p: &mut Particles, pair_i: &[u32], pair_j: &[u32], f: &PairForces, scratch: &mut SumScratch) {
    let (sums, radius) = ForceSums::of(p);
    scatter_pairs_range(0, sums, radius, pair_i, pair_j, f, 0, scratch);
}

/// [`crate::reference::scatter_pairs_range`] with its sums kept in `scratch` (a line per
/// slot of the range) and copied into `sums` at the end, torques multiplied by `radius`
/// there. Every component receives the same additions in the same order as in the reference
/// (a lane-wise vector addition is the scalar one per lane), so the bits are the
/// reference's. A range with at least one candidate of its own per [`FRONTIER_SLOTS`] slots
/// knows which lines hold sums by a frontier below which all do, a sparser one by a bit per
/// slot; both give the same bits, the choice is one of speed.
#[allow(clippy::too_many_arguments)]
pub fn scatter_pairs_range(lo: usize, sums: ForceSums<'_>, radius: &[f64], pair_i: &[u32], pair_j: &[u32], f: &PairForces, own: usize, scratch: &mut SumScratch) {
    let len = sums.fx.len();
    let (lines, touched) = scratch.parts(len);
    let own = own.min(pair_i.len());
    let own_candidates = pair_i[own..].partition_point(|&i| (i as usize) < lo + len);
    if own_candidates * FRONTIER_SLOTS >= len {
        sum_lines(lo, sums, radius, pair_i, pair_j, f, own, lines, Frontier { ready: 0 });
    } else {
        sum_lines(lo, sums, radius, pair_i, pair_j, f, own, lines, Marked { touched });
    }
}

/// A range has [`scatter_pairs_range`] use a frontier where it has a candidate of its own per
/// this many slots or more. Measured with every `m`-th candidate of a compressed packing
/// (`cargo bench --bench pair_kernel -- accumulate_by_density`, builds with this constant at 0
/// and at 10⁶): the frontier is faster down to about 0.35 candidates per slot, as fast near
/// 0.23 and slower at 0.09 (docs/performance.md, "Changes measured one against the other").
pub const FRONTIER_SLOTS: usize = 4;

/// [`scatter_pairs_range`] with the lines known by `known`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn sum_lines(lo: usize, sums: ForceSums<'_>, radius: &[f64], pair_i: &[u32], pair_j: &[u32], f: &PairForces, own: usize, lines: &mut [SumLine], mut known: impl SumLines) {
    let len = lines.len();
    let n = pair_i.len();
    let (pair_j, in_contact) = (&pair_j[..n], &f.in_contact[..n]);
    let (fx, fy, fz, cx, cy, cz) = (&f.fx[..n], &f.fy[..n], &f.fz[..n], &f.cx[..n], &f.cy[..n], &f.cz[..n]);
    let force = |k: usize| f64x4::from([fx[k], fy[k], fz[k], 0.0]);
    let lever = |k: usize| f64x4::from([cx[k], cy[k], cz[k], 0.0]);
    // lemma sum_lines_loops: begin
    // A slot `x` is the range's line `x − lo` if `(x − lo) mod 2⁶⁴ < len` (that is,
    // `lo ≤ x < lo + len`): one comparison, and the lines are then read and written without
    // a bounds check of their own (docs/design.md, "Accumulation").
    // Its three uses decide as the reference's `j < lo || j >= hi`, `i >= hi` and `j < hi`
    // do on a list sorted as required (proofs/accumulation_slot_test.smt2).
    let line_of = |x: u32| Some((x as usize).wrapping_sub(lo)).filter(|&s| s < len);
    // Pairs whose first slot lies below the range: only their second sphere can be ours.
    for k in 0..own.min(n) {
        let Some(j) = line_of(pair_j[k]) else { continue };
        if in_contact[k] {
            // SAFETY: `j < len`.
            unsafe { add_to_second(lines, &mut known, j, force(k), lever(k)) };
        }
    }
    // The sums of the first slot of the latest contact are held in registers while the
    // contacts of that slot follow one another (a sorted list gives each first slot one
    // run): the same additions in the same order as through its line, without a store and
    // reload between them. Only a pair of that slot with itself could touch the line
    // meanwhile; it subtracts from the held sums instead.
    const NONE: usize = usize::MAX;
    let (mut held, mut held_force, mut held_lever) = (NONE, f64x4::splat(0.0), f64x4::splat(0.0));
    for k in own..n {
        // Past the range (or, against the sorting `own` stands for, below it): done.
        let Some(i) = line_of(pair_i[k]) else { break };
        if !in_contact[k] {
            continue;
        }
        if i != held {
            // A new first slot: its line into registers (the last one's back first).
            if held != NONE {
                lines[held] = SumLine { force: held_force, lever: held_lever };
            }
            held = i;
            // SAFETY: `i < len`.
            let line = unsafe { known.take(lines, held) };
            (held_force, held_lever) = (line.force, line.lever);
        }
        let (fk, ck) = (force(k), lever(k));
        held_force += fk;
        // Both spheres turn with the same lever `c = −n × F_t` (n and F_t both flip).
        held_lever += ck;
        if let Some(j) = line_of(pair_j[k]) {
            if j == held {
                // A pair of a slot with itself: the reference subtracts from the same sums.
                held_force -= fk;
                held_lever += ck;
            } else {
                // SAFETY: `j < len`.
                unsafe { add_to_second(lines, &mut known, j, fk, ck) };
            }
        }
    }
    // lemma sum_lines_loops: end
    if held != NONE {
        lines[held] = SumLine { force: held_force, lever: held_lever };
    }
    known.write_out(lines, sums, &radius[..len]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference;

    /// A xorshift generator: the cases differ from one another, and every run sees the same.
    struct Cases(u64);

    impl Cases {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }

        /// Zero of either sign, or ±1e-12 to ±1e6.
        fn component(&mut self) -> f64 {
            match self.below(10) {
                0 => 0.0,
                1 => -0.0,
                _ => {
                    let magnitude = 10f64.powf(-12.0 + 18.0 * self.below(1 << 20) as f64 / (1 << 20) as f64);
                    if self.below(2) == 0 { magnitude } else { -magnitude }
                }
            }
        }
    }

    /// Both forms of the accumulation, each over the slot ranges between `cuts`, against the
    /// reference's ranges, bit for bit; the scratch (used before, so its lines hold stale
    /// sums) must be left clear.
    fn both_forms_are_the_reference(radius: &[f64], first: &[u32], second: &[u32], f: &PairForces, cuts: &[usize], scratch: &mut SumScratch) {
        let n = radius.len();
        let sum = |form: usize, scratch: &mut SumScratch| {
            let mut cols = [(); 6].map(|_| vec![f64::NAN; n]);
            let [fx, fy, fz, tx, ty, tz] = &mut cols;
            let mut rest = ForceSums { fx, fy, fz, tx, ty, tz };
            for w in cuts.windows(2) {
                let (lo, len) = (w[0], w[1] - w[0]);
                let (sums, tail) = rest.split_at(len);
                rest = tail;
                let own = first.partition_point(|&i| (i as usize) < lo);
                let radius = &radius[lo..lo + len];
                let (lines, touched) = scratch.parts(len);
                match form {
                    0 => reference::scatter_pairs_range(lo, sums, radius, first, second, f, own),
                    1 => sum_lines(lo, sums, radius, first, second, f, own, lines, Frontier { ready: 0 }),
                    _ => sum_lines(lo, sums, radius, first, second, f, own, lines, Marked { touched }),
                }
                assert!(scratch.is_clear(), "form {form} left bits set");
            }
            cols
        };
        let expected = sum(0, scratch);
        for form in [1, 2] {
            let got = sum(form, scratch);
            for (c, (e, g)) in expected.iter().zip(&got).enumerate() {
                for k in 0..n {
                    assert_eq!(e[k].to_bits(), g[k].to_bits(), "form {form}, column {c} of slot {k}: {} against {}", e[k], g[k]);
                }
            }
        }
    }

    /// Random lists sorted by `(first, second)` with `first < second` split into up to four
    /// ranges, from sparse (a pair per ten slots) to dense (five per slot, most in contact),
    /// and unsorted lists with repeated runs and pairs of a slot with itself over one range.
    #[test]
    fn frontier_and_marked_lines_give_the_references_bits() {
        let mut cases = Cases(0x9e37_79b9_7f4a_7c15);
        let mut scratch = SumScratch::default();
        for case in 0..3000 {
            let slots = 1 + cases.below(150);
            let sorted = case % 4 != 0;
            let pairs = cases.below(slots * 5 + 1);
            let mut list: Vec<(u32, u32)> = (0..pairs)
                .filter_map(|_| {
                    let (a, b) = (cases.below(slots) as u32, cases.below(slots) as u32);
                    match sorted {
                        true if a == b => None,
                        true => Some((a.min(b), a.max(b))),
                        false => Some((a, b)),
                    }
                })
                .collect();
            if sorted {
                list.sort_unstable();
                list.dedup();
            }
            let mut f = PairForces::default();
            f.resize(list.len());
            let touching = 1 + cases.below(4);
            for k in 0..list.len() {
                f.in_contact[k] = cases.below(4) < touching;
                (f.fx[k], f.fy[k], f.fz[k]) = (cases.component(), cases.component(), cases.component());
                (f.cx[k], f.cy[k], f.cz[k]) = (cases.component(), cases.component(), cases.component());
            }
            let radius: Vec<f64> = (0..slots).map(|_| 1e-4 + 1e-2 * cases.below(1000) as f64 / 1000.0).collect();
            let mut cuts = vec![0, slots];
            if sorted {
                cuts.extend((0..cases.below(4)).map(|_| cases.below(slots)));
            }
            cuts.sort_unstable();
            cuts.dedup();
            let (first, second): (Vec<u32>, Vec<u32>) = list.into_iter().unzip();
            both_forms_are_the_reference(&radius, &first, &second, &f, &cuts, &mut scratch);
        }
    }
}
