//! A small deterministic generator for the engine's randomised unit tests: the same cases on
//! every run and every machine, with no dependency.

/// One step of the 64-bit linear congruential generator; the new state.
fn step(s: &mut u64) -> u64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    *s
}

/// Uniform numbers in [0, 1) from the generator seeded with `seed`.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || (step(&mut s) >> 11) as f64 / (1u64 << 53) as f64
}

/// The same generator's high 31 bits, for picking among integers.
pub fn high_bits(seed: u64) -> impl FnMut() -> u64 {
    let mut s = seed;
    move || step(&mut s) >> 33
}
