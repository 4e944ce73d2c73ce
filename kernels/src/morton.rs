//! Morton (Z-order) codes: 21 bits per axis interleaved into a 63-bit key, and the
//! permutation that sorts particles by the code of their cell, so that particles close in
//! space are close in memory.

/// Bits per axis.
pub const BITS: u32 = 21;
/// Largest cell coordinate on one axis, `2²¹ − 1`.
pub const MAX_COORD: u32 = (1 << BITS) - 1;

// lemma morton_codes: begin
/// Spreads the low 21 bits of `v` so that bit `k` moves to bit `3k`.
///
/// The masks are the standard "magic bits" sequence: after each step the bits of `v` sit
/// in groups of 2^s separated by 2·2^s zeros.
#[inline]
pub fn spread(v: u32) -> u64 {
    let mut x = (v & MAX_COORD) as u64;
    x = (x | (x << SPREAD_SHIFTS[0])) & SPREAD_MASKS[0];
    x = (x | (x << SPREAD_SHIFTS[1])) & SPREAD_MASKS[1];
    x = (x | (x << SPREAD_SHIFTS[2])) & SPREAD_MASKS[2];
    x = (x | (x << SPREAD_SHIFTS[3])) & SPREAD_MASKS[3];
    x = (x | (x << SPREAD_SHIFTS[4])) & SPREAD_MASKS[4];
    x
}

/// Masks of [`spread`], from the widest groups to single bits.
pub const SPREAD_MASKS: [u64; 5] = [
    0x001f_0000_0000_ffff,
    0x001f_0000_ff00_00ff,
    0x100f_00f0_0f00_f00f,
    0x10c3_0c30_c30c_30c3,
    0x1249_2492_4924_9249,
];

/// Shifts of [`spread`]'s steps, step `s` shifting left by `SPREAD_SHIFTS[s]` before the mask
/// `SPREAD_MASKS[s]` (and [`compact`]'s, in reverse order, right).
pub const SPREAD_SHIFTS: [u32; 5] = [32, 16, 8, 4, 2];

/// Inverse of [`spread`]: gathers bits `3k` of `x` into bit `k`.
#[inline]
pub fn compact(x: u64) -> u32 {
    let mut x = x & SPREAD_MASKS[4];
    x = (x | (x >> SPREAD_SHIFTS[4])) & SPREAD_MASKS[3];
    x = (x | (x >> SPREAD_SHIFTS[3])) & SPREAD_MASKS[2];
    x = (x | (x >> SPREAD_SHIFTS[2])) & SPREAD_MASKS[1];
    x = (x | (x >> SPREAD_SHIFTS[1])) & SPREAD_MASKS[0];
    x = (x | (x >> SPREAD_SHIFTS[0])) & MAX_COORD as u64;
    x as u32
}

/// The Morton code of cell `(x, y, z)`, each coordinate `< 2²¹`: bit `3k` is bit `k` of `x`,
/// bit `3k+1` of `y`, bit `3k+2` of `z`.
#[inline]
pub fn encode(x: u32, y: u32, z: u32) -> u64 {
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

/// Inverse of [`encode`].
#[inline]
pub fn decode(code: u64) -> (u32, u32, u32) {
    (compact(code), compact(code >> 1), compact(code >> 2))
}
// lemma morton_codes: end

/// Cell coordinate of `x` in a grid starting at `lo` with cells of width `h`, clamped to
/// `[0, 2²¹ − 1]` (a non-finite position maps to cell 0 and is caught elsewhere).
#[inline]
pub fn cell_coordinate(x: f64, lo: f64, h: f64) -> u32 {
    let c = ((x - lo) / h).floor();
    if c >= MAX_COORD as f64 {
        MAX_COORD
    } else if c >= 0.0 {
        c as u32
    } else {
        0
    }
}

/// Fills `order` with the slots `0..codes.len()` sorted by `(codes[k], k)`: a stable sort
/// by Morton code. `scratch` is reused storage for the keyed pairs.
pub fn sort_order(codes: &[u64], order: &mut [u32], scratch: &mut [(u64, u32)]) {
    for (k, (s, &c)) in scratch.iter_mut().zip(codes).enumerate() {
        *s = (c, k as u32);
    }
    scratch.sort_unstable();
    for (o, &(_, k)) in order.iter_mut().zip(scratch.iter()) {
        *o = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_decode_round_trip() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let (x, y, z) = ((s >> 1) as u32 & MAX_COORD, (s >> 22) as u32 & MAX_COORD, (s >> 43) as u32 & MAX_COORD);
            assert_eq!(decode(encode(x, y, z)), (x, y, z));
        }
        assert_eq!(encode(MAX_COORD, MAX_COORD, MAX_COORD), (1u64 << 63) - 1);
        assert_eq!(encode(1, 0, 0), 1);
        assert_eq!(encode(0, 1, 0), 2);
        assert_eq!(encode(0, 0, 1), 4);
    }
}
