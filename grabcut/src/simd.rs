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
