//! The batch layout and branch-free selection of the per-pixel loops.
//!
//! The hot loops ([`crate::score`], k-means' nearest centre) are plain loops
//! over fixed-size lanes that the compiler vectorises. A per-lane
//! `if c { a } else { b }` on the baseline x86-64 target (SSE2, no blend
//! instruction) is often compiled as a branch per lane, which stops the
//! vectorisation; the same choice written with bit masks becomes packed
//! and/or instructions. (Measured: the nearest-centre loop had 57 scalar
//! instructions with `if`, 1 with masks.)

use crate::feature::Feature;

/// Runs `f` compiled for AVX2 when the CPU has it, else as built (SSE2 on the
/// baseline x86-64 target). The lane loops are plain `f32`/`u32` arithmetic
/// and selections, without fused multiply-adds (Rust never contracts `a * b +
/// c`), so both versions give bit-identical results; AVX2 only does twice the
/// lanes per instruction. `f` and what it calls must be `#[inline(always)]`
/// for the AVX2 code generation to reach them.
#[inline(always)]
pub(crate) fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { avx2(f) };
        }
    }
    f()
}

/// All ones if `c`, else zero.
#[inline(always)]
pub(crate) fn mask(c: bool) -> u32 {
    u32::from(c).wrapping_neg()
}

/// `a` where `m` is all ones, `b` where it is zero.
#[inline(always)]
pub(crate) fn select(m: u32, a: f32, b: f32) -> f32 {
    f32::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// `a` where `m` is all ones, `b` where it is zero.
#[inline(always)]
pub(crate) fn select_u32(m: u32, a: u32, b: u32) -> u32 {
    (a & m) | (b & !m)
}

/// Pixels (or points) per batch of the vectorised loops.
pub(crate) const BATCH: usize = 32;

/// Up to [`BATCH`] features as four planes (r, g, b, d), lane by lane; lanes
/// past the input repeat its first feature (callers do not write them back).
#[allow(clippy::needless_range_loop)] // lanes of fixed-size arrays
#[inline(always)]
pub(crate) fn planes(features: &[Feature]) -> [[f32; BATCH]; 4] {
    let mut z = [[0.0f32; BATCH]; 4];
    for l in 0..BATCH {
        let f = features[if l < features.len() { l } else { 0 }];
        for c in 0..4 {
            z[c][l] = f[c];
        }
    }
    z
}
