//! The hot loop of GrabCut: a mixture's region costs for many feature vectors
//! at once.
//!
//! Every iteration scores every distinct colour of the image (its palette
//! entries) under both mixtures (Eq. 3), which is most of GrabCut's
//! arithmetic. [`Gmm::cost_and_component`] does it for one
//! pixel in f64, one component after another; a [`Scorer`] does the same in f32
//! for a batch of [`BATCH`] pixels, component by component over the batch, so the
//! compiler vectorises across pixels, and it replaces libm's `exp` and `ln` by
//! branch-free polynomials that vectorise too.
//!
//! Precision: f32 carries ~7 digits and a cost is a few tens (the t-links clamp
//! differences at 1000), so the error is far below 1e-3, the resolution of the
//! integer capacities; costs are summed in f64. The test allows 1e-4 relative
//! against the f64 reference (measured: at most 2.2e-7 relative).

// Per-lane loops over fixed-size arrays read best with indices.
#![allow(clippy::needless_range_loop)]

use crate::DataTerm;
use crate::feature::Feature;
use crate::gmm::Gmm;
use crate::simd::{BATCH, mask, planes, select, select_u32, with_avx2};

/// Components a scorer holds at most (as [`Gmm::from_samples`] allows).
const MAX_K: usize = 16;

/// One component in f32: mean, the inverse Cholesky factor of the colour
/// covariance (lower triangle, row by row) and, with depth, of the 4-D one.
#[derive(Debug, Clone, Copy)]
struct Component {
    mean: [f32; 4],
    inv3: [f32; 6],
    logdet3: f32,
    inv4: [f32; 10],
    logdet4: f32,
    /// `-ln pi_k`, infinite for an empty component.
    neg_log_w: f32,
}

/// A mixture prepared for batched scoring.
#[derive(Debug, Clone)]
pub(crate) struct Scorer {
    components: Vec<Component>,
    depth: bool,
    term: DataTerm,
}

impl Scorer {
    /// Prepares `gmm` for scoring under `term`. Empty components get infinite
    /// costs, so they are never chosen.
    pub(crate) fn new(gmm: &Gmm, term: DataTerm) -> Self {
        let depth = gmm.has_depth();
        let components = gmm
            .components()
            .iter()
            .zip(gmm.weights())
            .take(MAX_K)
            .map(|(g, &w)| {
                let lower3 = g.inv3_lower();
                let (inv4, logdet4) = g.inv4_lower().unwrap_or(([0.0; 10], f64::INFINITY));
                let mean = g.mean();
                let empty = w <= 0.0;
                Component {
                    mean: [
                        mean[0] as f32,
                        mean[1] as f32,
                        mean[2] as f32,
                        if depth { mean[3] as f32 } else { 0.0 },
                    ],
                    inv3: lower3.0.map(|v| v as f32),
                    logdet3: if empty {
                        f32::INFINITY
                    } else {
                        lower3.1 as f32
                    },
                    inv4: inv4.map(|v| v as f32),
                    logdet4: if empty { f32::INFINITY } else { logdet4 as f32 },
                    neg_log_w: if empty {
                        f32::INFINITY
                    } else {
                        -(w.ln()) as f32
                    },
                }
            })
            .collect();
        Self {
            components,
            depth,
            term,
        }
    }

    /// Region cost and component of every pixel of `features` (any length),
    /// written to `cost` and `comp` (same length): the f32 counterpart of
    /// [`Gmm::cost_and_component`].
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub(crate) fn score(&self, features: &[Feature], cost: &mut [f32], comp: &mut [u8]) {
        assert!(features.len() == cost.len() && features.len() == comp.len());
        with_avx2(
            #[inline(always)]
            || {
                for ((f, c), k) in features
                    .chunks(BATCH)
                    .zip(cost.chunks_mut(BATCH))
                    .zip(comp.chunks_mut(BATCH))
                {
                    self.score_batch(f, c, k);
                }
            },
        );
    }

    #[inline(always)]
    fn score_batch(&self, features: &[Feature], cost: &mut [f32], comp: &mut [u8]) {
        let n = features.len();
        let z = planes(features);
        // c2[k] = ln det + Mahalanobis^2 of each lane under component k.
        let k_n = self.components.len();
        let mut c2 = [[0.0f32; BATCH]; MAX_K];
        for (k, m) in self.components.iter().enumerate() {
            let out = &mut c2[k];
            let a = &m.inv3;
            for l in 0..BATCH {
                let d0 = z[0][l] - m.mean[0];
                let d1 = z[1][l] - m.mean[1];
                let d2 = z[2][l] - m.mean[2];
                let y0 = a[0] * d0;
                let y1 = a[1] * d0 + a[2] * d1;
                let y2 = a[3] * d0 + a[4] * d1 + a[5] * d2;
                out[l] = m.logdet3 + y0 * y0 + y1 * y1 + y2 * y2;
            }
            if self.depth {
                let b = &m.inv4;
                for l in 0..BATCH {
                    let d0 = z[0][l] - m.mean[0];
                    let d1 = z[1][l] - m.mean[1];
                    let d2 = z[2][l] - m.mean[2];
                    let d3 = z[3][l] - m.mean[3];
                    let y0 = b[0] * d0;
                    let y1 = b[1] * d0 + b[2] * d1;
                    let y2 = b[3] * d0 + b[4] * d1 + b[5] * d2;
                    let y3 = b[6] * d0 + b[7] * d1 + b[8] * d2 + b[9] * d3;
                    let four = m.logdet4 + y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3;
                    // A pixel without a reading keeps the colour marginal.
                    out[l] = select(mask(z[3][l].is_nan()), out[l], four);
                }
            }
        }
        // D_k = -ln pi_k + c2 / 2 (Eq. 3); the smallest, and the component chosen.
        let mut lo = [f32::INFINITY; BATCH];
        let mut best = [0u32; BATCH];
        let mut likely = [f32::INFINITY; BATCH];
        // OpenCV's mixture term assigns by the likelihood without the weight.
        let by_weight = self.term == DataTerm::BestComponent;
        for (k, m) in self.components.iter().enumerate() {
            for l in 0..BATCH {
                let raw = c2[k][l];
                let d = m.neg_log_w + 0.5 * raw;
                c2[k][l] = d;
                let by = if by_weight { d } else { raw };
                let better = mask(by < likely[l]);
                likely[l] = select(better, by, likely[l]);
                best[l] = select_u32(better, k as u32, best[l]);
                lo[l] = lo[l].min(d);
            }
        }
        let out = match self.term {
            DataTerm::BestComponent => lo,
            DataTerm::Mixture => {
                // -ln sum_k e^-D_k = lo - ln sum_k e^-(D_k - lo); terms more than 36
                // above the smallest are below f32's resolution of the sum (>= 1).
                let mut sum = [0.0f32; BATCH];
                for k in 0..k_n {
                    for l in 0..BATCH {
                        let d = c2[k][l] - lo[l];
                        let e = exp_neg(d.min(36.0));
                        sum[l] += select(mask(d < 36.0), e, 0.0);
                    }
                }
                let mut out = [0.0f32; BATCH];
                for l in 0..BATCH {
                    let v = lo[l] - ln_ge1(sum[l].max(1.0));
                    out[l] = select(mask(lo[l].is_finite()), v, lo[l]);
                }
                out
            }
        };
        cost.copy_from_slice(&out[..n]);
        for (c, &b) in comp.iter_mut().zip(&best) {
            *c = b as u8;
        }
    }
}

/// `e^-d` for `d` in [0, 36], relative error below 4e-7 (the polynomial 1.2e-7, the rest f32 rounding): `e^-d = 2^n e^r` with
/// `n = round(-d / ln 2)`, `|r| <= ln 2 / 2`, and a degree-6 Taylor polynomial
/// for `e^r` (remainder `|r|^7 / 7! < 1.2e-7`).
#[inline(always)]
fn exp_neg(d: f32) -> f32 {
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // Rounding by adding 1.5 * 2^23 (exact for |t| < 2^22), branch-free.
    const ROUND: f32 = 12_582_912.0;
    let x = -d;
    let t = x * std::f32::consts::LOG2_E + ROUND;
    let n = t - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // 2^n from its exponent bits (n >= -52 here, a normal f32); n as an integer
    // is t's mantissa minus ROUND's, integer arithmetic that vectorises.
    let n_int = t.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(n_int.wrapping_add(127) << 23);
    p * scale
}

/// `ln x` for `x` in [1, 2^24], absolute error below 1e-6: `x = 2^e m` with
/// `m` in [sqrt(1/2), sqrt 2), and `ln m = 2 atanh(s)`, `s = (m - 1) / (m + 1)`,
/// `|s| < 0.172`, to the s^9 term (remainder < 2.5e-10).
#[inline(always)]
fn ln_ge1(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = select(mask(big), 0.5 * m, m);
    e += i32::from(big);
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series = 2.0 * s * (1.0 + s2 * (1.0 / 3.0 + s2 * (0.2 + s2 * (1.0 / 7.0 + s2 / 9.0))));
    e as f32 * std::f32::consts::LN_2 + series
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gmm::Gmm;

    /// A small deterministic generator for test features.
    fn lcg(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*state >> 40) as f32) / ((1u64 << 24) as f32)
    }

    fn features(n: usize, depth: bool, seed: u64) -> Vec<Feature> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                let d = if depth && i % 3 != 0 {
                    500.0 + 400.0 * lcg(&mut s)
                } else {
                    f32::NAN
                };
                [
                    255.0 * lcg(&mut s),
                    255.0 * lcg(&mut s),
                    255.0 * lcg(&mut s),
                    d,
                ]
            })
            .collect()
    }

    /// The AVX2 build of the lane loops (where the CPU has it) gives the same
    /// bits as the baseline build.
    #[test]
    fn avx2_and_baseline_agree_bit_for_bit() {
        for depth in [false, true] {
            let train = features(600, depth, 3);
            let assign: Vec<u8> = (0..train.len()).map(|i| (i % 5) as u8).collect();
            let gmm = Gmm::from_samples(&train, &assign, 5).unwrap();
            let test = features(777, depth, 5);
            for term in [DataTerm::Mixture, DataTerm::BestComponent] {
                let s = Scorer::new(&gmm, term);
                let (mut c1, mut k1) = (vec![0.0f32; test.len()], vec![0u8; test.len()]);
                s.score(&test, &mut c1, &mut k1);
                let (mut c2, mut k2) = (vec![0.0f32; test.len()], vec![0u8; test.len()]);
                for ((f, c), k) in test
                    .chunks(BATCH)
                    .zip(c2.chunks_mut(BATCH))
                    .zip(k2.chunks_mut(BATCH))
                {
                    s.score_batch(f, c, k); // compiled for the baseline target
                }
                assert_eq!(k1, k2);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&c1), bits(&c2), "{term:?}, depth {depth}");
            }
        }
    }

    #[test]
    fn exp_and_ln_match_libm() {
        for i in 0..=36_000 {
            let d = i as f32 * 1e-3;
            let (ours, exact) = (exp_neg(d), (-f64::from(d)).exp());
            assert!(
                (f64::from(ours) - exact).abs() <= 4e-7 * exact,
                "exp(-{d}): {ours} vs {exact}"
            );
        }
        for i in 0..=100_000 {
            let x = 1.0 + i as f32 * 1.5e-4;
            let (ours, exact) = (ln_ge1(x), f64::from(x).ln());
            assert!(
                (f64::from(ours) - exact).abs() < 1e-6,
                "ln {x}: {ours} vs {exact}"
            );
        }
        assert!((f64::from(ln_ge1(1e6)) - 1e6f64.ln()).abs() < 2e-6);
    }

    /// The batched f32 costs equal the f64 reference within 1e-4 (relative to
    /// the cost's size) and choose the same component wherever the choice is
    /// not a near-tie, for both data terms, with and without depth, with an
    /// empty component and a batch that is not full.
    #[test]
    fn scorer_matches_the_f64_reference() {
        for depth in [false, true] {
            let train = features(900, depth, 7);
            // Components by colour band, one left empty (index 3).
            let assign: Vec<u8> = train
                .iter()
                .map(|f| match (f[0] / 64.0) as u8 {
                    3 => 4,
                    k => k,
                })
                .collect();
            let gmm = Gmm::from_samples(&train, &assign, 5).unwrap();
            assert_eq!(gmm.weights()[3], 0.0);
            let test = features(1000 + 7, depth, 99);
            for term in [DataTerm::Mixture, DataTerm::BestComponent] {
                let s = Scorer::new(&gmm, term);
                let mut cost = vec![0.0f32; test.len()];
                let mut comp = vec![0u8; test.len()];
                s.score(&test, &mut cost, &mut comp);
                let mut same = 0;
                for (i, f) in test.iter().enumerate() {
                    let (c, k) = gmm.cost_and_component(f, term);
                    let err = (f64::from(cost[i]) - c).abs();
                    assert!(
                        err <= 1e-4 * c.abs().max(10.0),
                        "{term:?} {i}: {} vs {c}",
                        cost[i]
                    );
                    assert_ne!(comp[i], 3, "the empty component is never chosen");
                    same += usize::from(comp[i] == k);
                }
                assert!(same >= test.len() - 2, "{term:?}: {same} of {}", test.len());
            }
        }
    }
}
