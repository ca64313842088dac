//! Counter-based random deviates: the `index`-th deviate of stream `stream` of run `seed`
//! is a pure function of the three, so any part of a random record (one wheel's road, one
//! variant of a tolerance study) can be generated alone, in any order, on any machine, and
//! comes out bit-identical.

use std::f64::consts::PI;

/// A 64-bit mix of `x` (SplitMix64's finaliser: Steele, Lea & Flood 2014), the counter-based
/// generator's core.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A standard normal deviate for `(seed, stream, index)` (Box–Muller on two uniforms).
pub fn normal(seed: u64, stream: u64, index: u64) -> f64 {
    let u = |k: u64| uniform(seed, stream, 2 * index + k);
    (-2.0 * u(0).ln()).sqrt() * (2.0 * PI * u(1)).cos()
}

/// A uniform deviate in (0, 1) for `(seed, stream, index)`, counter-based like [`normal`].
pub fn uniform(seed: u64, stream: u64, index: u64) -> f64 {
    let base = mix(seed ^ mix(stream.wrapping_add(0x5851_f42d_4c95_7f2d)));
    ((mix(base ^ mix(index)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}
