//! The instruction set the binary was compiled for, and a start-up check that the CPU has it.
//!
//! Every crate is compiled for one level (`.cargo/config.toml`: x86-64-v3 = AVX2 + FMA), so
//! that developers, CI and users get the same bits. Running such a binary on an older CPU
//! would die of SIGILL at the first AVX2 instruction; [`check`] turns that into a message.

/// The instruction-set level the binary was compiled for.
pub fn compiled_level() -> &'static str {
    if cfg!(target_feature = "avx512f") {
        "x86-64-v4 (AVX-512)"
    } else if cfg!(all(target_feature = "avx2", target_feature = "fma")) {
        "x86-64-v3 (AVX2 + FMA)"
    } else if cfg!(target_arch = "x86_64") {
        "x86-64 (SSE2)"
    } else {
        std::env::consts::ARCH
    }
}

/// The registers the contact stage's code runs with: AVX-512VL's 32 where the CPU has
/// AVX-512F and AVX-512VL (detected at run time, in any build; the same bits,
/// `granula_kernels::simd::wide_registers`, which also selects the horizon test's eight-lane
/// form), else the compiled level's 16.
pub fn contact_registers() -> &'static str {
    if granula_kernels::simd::wide_registers() {
        "AVX-512VL, 32 vector registers (detected at run time)"
    } else {
        "16 vector registers"
    }
}

/// How the horizon test reads the travels (`granula_kernels::horizon::hardware_gathers`:
/// one load per lane on AMD's CPUs, where gathers are slow; the same results).
pub fn horizon_travel_reads() -> &'static str {
    if granula_kernels::horizon::hardware_gathers() {
        "hardware gathers"
    } else {
        "one load per lane"
    }
}

/// The CPU the timings come from, as Linux names it (`/proc/cpuinfo`'s first processor:
/// model name, vendor, family and model, e.g. `AMD EPYC (AuthenticAMD, family 25, model
/// 17)`), or `unknown` where that file is not there. Printed beside every timing, because the
/// ratios against other codes depend on it (docs/performance.md, "Impact benchmark against
/// LIGGGHTS 3.8": the same code's ratio differs from host to host).
pub fn model() -> String {
    std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|text| model_from_cpuinfo(&text)).unwrap_or_else(|| "unknown".into())
}

/// [`model`] from the text of a `/proc/cpuinfo`; `None` without a `model name` line in its
/// first processor's block.
pub fn model_from_cpuinfo(text: &str) -> Option<String> {
    let first = text.split("\n\n").next()?;
    let field = |key: &str| {
        first.lines().find_map(|line| {
            let (k, v) = line.split_once(':')?;
            (k.trim() == key).then(|| v.trim().to_string())
        })
    };
    let name = field("model name")?;
    let detail: Vec<String> = [("vendor_id", ""), ("cpu family", "family "), ("model", "model ")]
        .iter()
        .filter_map(|&(key, label)| field(key).map(|v| format!("{label}{v}")))
        .collect();
    Some(if detail.is_empty() { name } else { format!("{name} ({})", detail.join(", ")) })
}

/// `Err` with the fix when this CPU lacks an instruction set the binary was compiled for.
pub fn check() -> Result<(), String> {
    #[cfg(target_arch = "x86_64")]
    {
        let needed: &[(&str, bool, bool)] = &[
            ("avx2", cfg!(target_feature = "avx2"), std::arch::is_x86_feature_detected!("avx2")),
            ("fma", cfg!(target_feature = "fma"), std::arch::is_x86_feature_detected!("fma")),
            ("avx512f", cfg!(target_feature = "avx512f"), std::arch::is_x86_feature_detected!("avx512f")),
        ];
        let missing: Vec<&str> = needed.iter().filter(|(_, built, has)| *built && !*has).map(|(n, _, _)| *n).collect();
        if !missing.is_empty() {
            return Err(format!(
                "this granula was compiled for {} but this CPU lacks {}; rebuild for it with \
                 `RUSTFLAGS=\"-C target-cpu=native\" cargo build --release` (or `-C target-cpu=x86-64` \
                 for any x86-64 CPU)",
                compiled_level(),
                missing.join(", ")
            ));
        }
    }
    Ok(())
}
