//! `sin` and `cos` of a joint angle together, for the forward kinematics.
//!
//! A numeric IK solve evaluates the chain some ten times, each a sine and
//! cosine per joint: libm's `sin_cos` was a sixth of the solve's time. Joint
//! angles are small (within a few turns), so a plain reduction to
//! [-pi/4, pi/4] by a multiple of pi/2 (Cody-Waite, pi/2 in three parts) and
//! the minimax polynomials of Cephes' `sin.c` on that interval give the values
//! to within 2 ulp (checked against libm by the tests) at a fraction of the cost.
//! Angles beyond [`FAST_LIMIT`] go to libm.

// The constants are Cephes' digits as published, more than f64 holds.
#![allow(clippy::excessive_precision)]

/// Largest |x| reduced here (beyond, the three-part reduction loses bits).
const FAST_LIMIT: f64 = 1.0e5;

// pi/2 = P1 + P2 + P3, each exactly representable with trailing zero bits so
// that n * Pi is exact for the n of |x| <= FAST_LIMIT.
const P1: f64 = 1.570_796_251_296_997_070_3;
const P2: f64 = 7.549_789_415_861_596_353_4e-8;
const P3: f64 = 5.390_302_858_158_119_052_9e-15;

/// Cephes `sin.c`: sin x = x + x^3 S(x^2), cos x = 1 - x^2/2 + x^4 C(x^2) on
/// [-pi/4, pi/4].
const S: [f64; 6] = [
    1.589_623_015_765_465_680_60e-10,
    -2.505_074_776_285_780_728_66e-8,
    2.755_731_362_138_572_452_13e-6,
    -1.984_126_982_958_953_859_96e-4,
    8.333_333_333_322_118_588_78e-3,
    -1.666_666_666_666_663_072_95e-1,
];
const C: [f64; 6] = [
    -1.135_853_652_138_768_173_00e-11,
    2.087_570_084_197_473_167_78e-9,
    -2.755_731_417_929_673_881_12e-7,
    2.480_158_728_885_170_453_48e-5,
    -1.388_888_888_887_305_641_16e-3,
    4.166_666_666_666_659_292_18e-2,
];

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > FAST_LIMIT {
        return x.sin_cos(); // large or not finite
    }
    let n = (x * std::f64::consts::FRAC_2_PI).round();
    let r = ((x - n * P1) - n * P2) - n * P3;
    let z = r * r;
    let poly = |c: &[f64; 6]| c.iter().fold(0.0, |acc, &k| acc * z + k);
    let s = r + r * z * poly(&S);
    let c = 1.0 - 0.5 * z + z * z * poly(&C);
    // x = n pi/2 + r: rotate (sin r, cos r) by n quarter turns.
    match (n as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// Within 2 ulp of libm (or 1e-16 absolute near a zero) over ±20 turns and
    /// at the quadrant boundaries; libm's values beyond the fast range.
    #[test]
    fn matches_libm() {
        let mut worst = 0.0f64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            for (v, v0) in [(s, s0), (c, c0)] {
                let e = if v0.abs() < 1e-3 {
                    (v - v0).abs() / 1e-16
                } else {
                    ulps(v, v0) / 2.0
                };
                worst = worst.max(e);
                assert!(e <= 1.0, "x = {x}: {v} vs {v0}");
            }
        };
        for i in -2_000_000..=2_000_000 {
            check(f64::from(i) * 6.283e-5);
        }
        for k in -80..=80 {
            let q = f64::from(k) * std::f64::consts::FRAC_PI_2;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                check(q + d);
            }
        }
        assert!(worst <= 1.0);
        assert_eq!(sin_cos(3.0e6), 3.0e6f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
