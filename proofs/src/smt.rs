//! SMT-LIB text of Rust numbers, shared by the generators.

/// `x` as an exact SMT-LIB real (every finite f64 is an integer over a power of two).
pub fn smt_real(x: f64) -> String {
    assert!(x.is_finite() && x >= 0.0, "{x} is not a finite non-negative constant");
    let (mut num, mut den) = (x, 1u128);
    while num.fract() != 0.0 {
        num *= 2.0;
        den *= 2;
    }
    assert!(num < 2f64.powi(100), "{x} is too large for this printer");
    if den == 1 {
        format!("{num:.1}")
    } else {
        format!("(/ {num:.1} {den}.0)")
    }
}

/// `u = 2^-53` of f64 as an exact SMT-LIB real.
pub fn f64_unit_roundoff() -> String {
    smt_real(f64::EPSILON / 2.0)
}

/// A 64-bit bit-vector literal.
pub fn bv64(x: u64) -> String {
    format!("#x{x:016x}")
}
