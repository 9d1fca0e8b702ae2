//! Gaussian mixture models with full covariances over colour and, where the
//! pixel has one, depth.
//!
//! A component is a 4-D Gaussian over `[r, g, b, d]`; a pixel without a depth
//! reading is scored by the colour marginal (the upper-left 3x3 block), which is
//! the exact likelihood of what was observed. Colour-only models have no depth
//! part at all.
//!
//! The cost of pixel z under component k is the paper's Eq. 3,
//!
//! ```text
//! D_k(z) = -ln pi_k + 1/2 ln det Sigma_k + 1/2 (z - mu_k)^T Sigma_k^-1 (z - mu_k)
//! ```
//!
//! (without the (2 pi)^(d/2) constant, which OpenCV drops too; it is the same for
//! both models of a pixel and cancels in the cut).
//!
//! Fitting is from *sufficient statistics* (counts, sums and sums of products of
//! the samples assigned to each component), so the negative log-likelihood of any
//! parameters on those samples is known without another pass over the pixels:
//! that is what lets GrabCut keep a component's old parameters when a
//! regularised refit would be worse, and so guarantee an energy that never rises.

// Small dense matrix code reads best with index loops.
#![allow(clippy::needless_range_loop)]

use crate::feature::{Feature, has_depth};

/// Added to a covariance's diagonal when it is singular (OpenCV: 0.01 when
/// det <= 1e-6); multiplied by 10 until the Cholesky factorisation succeeds.
const REGULARISATION: f64 = 0.01;
const SINGULAR_DET: f64 = 1e-6;

/// Sufficient statistics of the samples of one component.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Stats {
    /// Samples with depth: count, sum, sum of outer products (4-D).
    nv: f64,
    sv: [f64; 4],
    ssv: [[f64; 4]; 4],
    /// Samples without depth (3-D).
    ni: f64,
    si: [f64; 3],
    ssi: [[f64; 3]; 3],
}

impl Stats {
    #[inline]
    pub(crate) fn add(&mut self, f: &Feature) {
        self.add_weighted(f, 1.0);
    }

    /// Adds `w` samples equal to `f` (with `w = 1`, the bits of adding one).
    #[inline]
    pub(crate) fn add_weighted(&mut self, f: &Feature, w: f64) {
        let z = [
            f64::from(f[0]),
            f64::from(f[1]),
            f64::from(f[2]),
            f64::from(f[3]),
        ];
        if has_depth(f) {
            self.nv += w;
            for a in 0..4 {
                self.sv[a] += w * z[a];
                for b in a..4 {
                    self.ssv[a][b] += w * z[a] * z[b];
                }
            }
        } else {
            self.ni += w;
            for a in 0..3 {
                self.si[a] += w * z[a];
                for b in a..3 {
                    self.ssi[a][b] += w * z[a] * z[b];
                }
            }
        }
    }

    pub(crate) fn merge(&mut self, o: &Self) {
        self.nv += o.nv;
        self.ni += o.ni;
        for a in 0..4 {
            self.sv[a] += o.sv[a];
            for b in 0..4 {
                self.ssv[a][b] += o.ssv[a][b];
            }
        }
        for a in 0..3 {
            self.si[a] += o.si[a];
            for b in 0..3 {
                self.ssi[a][b] += o.ssi[a][b];
            }
        }
    }

    pub(crate) fn count(&self) -> f64 {
        self.nv + self.ni
    }

    fn ss_v(&self, a: usize, b: usize) -> f64 {
        if a <= b {
            self.ssv[a][b]
        } else {
            self.ssv[b][a]
        }
    }

    fn ss_i(&self, a: usize, b: usize) -> f64 {
        if a <= b {
            self.ssi[a][b]
        } else {
            self.ssi[b][a]
        }
    }
}

/// Lower Cholesky factor of an n x n (n <= 4) symmetric matrix, or `None` if it
/// is not positive definite.
fn cholesky<const N: usize>(m: &[[f64; N]; N]) -> Option<[[f64; N]; N]> {
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Inverse of a lower-triangular matrix.
fn invert_lower<const N: usize>(l: &[[f64; N]; N]) -> [[f64; N]; N] {
    let mut inv = [[0.0; N]; N];
    for i in 0..N {
        inv[i][i] = 1.0 / l[i][i];
        for j in 0..i {
            let mut s = 0.0;
            for k in j..i {
                s -= l[i][k] * inv[k][j];
            }
            inv[i][j] = s / l[i][i];
        }
    }
    inv
}

/// Factorises `cov`, regularising it if singular: returns the inverse Cholesky
/// factor, ln det, and the covariance actually used.
fn factor<const N: usize>(cov: &[[f64; N]; N]) -> ([[f64; N]; N], f64, [[f64; N]; N]) {
    let mut c = *cov;
    let mut eps = REGULARISATION;
    for attempt in 0..12 {
        if let Some(l) = cholesky(&c) {
            let logdet: f64 = 2.0 * (0..N).map(|i| l[i][i].ln()).sum::<f64>();
            if logdet > SINGULAR_DET.ln() || attempt > 0 {
                return (invert_lower(&l), logdet, c);
            }
        }
        for (i, row) in c.iter_mut().enumerate() {
            row[i] += eps;
        }
        if attempt > 0 {
            eps *= 10.0;
        }
    }
    // Non-finite input: fall back to a broad isotropic Gaussian.
    let mut c = [[0.0; N]; N];
    let mut inv = [[0.0; N]; N];
    for i in 0..N {
        c[i][i] = 1e4;
        inv[i][i] = 1e-2;
    }
    (inv, N as f64 * 1e4f64.ln(), c)
}

/// One Gaussian component over colour (+ depth).
#[derive(Debug, Clone, PartialEq)]
pub struct Gaussian {
    mean: [f64; 4],
    cov: [[f64; 4]; 4],
    inv3: [[f64; 3]; 3],
    logdet3: f64,
    /// The 4-D factor, when the model has a depth part.
    inv4: Option<([[f64; 4]; 4], f64)>,
}

impl Gaussian {
    /// Mean `[r, g, b, d]` (`d` NaN for a colour-only model).
    #[must_use]
    pub fn mean(&self) -> [f64; 4] {
        self.mean
    }

    /// Covariance (as used, after any regularisation); the depth row and column
    /// are zero for a colour-only model.
    #[must_use]
    pub fn covariance(&self) -> [[f64; 4]; 4] {
        self.cov
    }

    /// Whether the component models depth.
    #[must_use]
    pub fn has_depth(&self) -> bool {
        self.inv4.is_some()
    }

    /// The colour part's inverse Cholesky factor (lower triangle, row by row)
    /// and its `ln det`.
    pub(crate) fn inv3_lower(&self) -> ([f64; 6], f64) {
        let a = &self.inv3;
        (
            [a[0][0], a[1][0], a[1][1], a[2][0], a[2][1], a[2][2]],
            self.logdet3,
        )
    }

    /// The 4-D inverse Cholesky factor (lower triangle, row by row) and its
    /// `ln det`, when the component models depth.
    pub(crate) fn inv4_lower(&self) -> Option<([f64; 10], f64)> {
        self.inv4.as_ref().map(|(a, logdet)| {
            (
                [
                    a[0][0], a[1][0], a[1][1], a[2][0], a[2][1], a[2][2], a[3][0], a[3][1],
                    a[3][2], a[3][3],
                ],
                *logdet,
            )
        })
    }

    /// `ln det + Mahalanobis^2` of a feature, the part of D_k that depends on k's
    /// Gaussian.
    #[inline]
    fn cost2(&self, f: &Feature) -> f64 {
        let d = [
            f64::from(f[0]) - self.mean[0],
            f64::from(f[1]) - self.mean[1],
            f64::from(f[2]) - self.mean[2],
        ];
        match &self.inv4 {
            Some((inv, logdet)) if has_depth(f) => {
                let dd = f64::from(f[3]) - self.mean[3];
                let y0 = inv[0][0] * d[0];
                let y1 = inv[1][0] * d[0] + inv[1][1] * d[1];
                let y2 = inv[2][0] * d[0] + inv[2][1] * d[1] + inv[2][2] * d[2];
                let y3 = inv[3][0] * d[0] + inv[3][1] * d[1] + inv[3][2] * d[2] + inv[3][3] * dd;
                logdet + y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3
            }
            _ => {
                let inv = &self.inv3;
                let y0 = inv[0][0] * d[0];
                let y1 = inv[1][0] * d[0] + inv[1][1] * d[1];
                let y2 = inv[2][0] * d[0] + inv[2][1] * d[1] + inv[2][2] * d[2];
                self.logdet3 + y0 * y0 + y1 * y1 + y2 * y2
            }
        }
    }

    /// Fits from statistics. `depth_fallback` = (mean, variance) of depth used when
    /// the model has depth but these samples have none; `None` = colour-only.
    fn fit(s: &Stats, depth_fallback: Option<(f64, f64)>) -> Self {
        let n = s.count().max(1.0);
        let mut mean = [0.0; 4];
        for c in 0..3 {
            mean[c] = (s.sv[c] + s.si[c]) / n;
        }
        let mut cov = [[0.0; 4]; 4];
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] = (s.ss_v(a, b) + s.ss_i(a, b)) / n - mean[a] * mean[b];
            }
        }
        let mut c3 = [[0.0; 3]; 3];
        for a in 0..3 {
            c3[a].copy_from_slice(&cov[a][..3]);
        }
        let (inv3, logdet3, c3) = factor(&c3);
        for a in 0..3 {
            cov[a][..3].copy_from_slice(&c3[a]);
        }
        let inv4 = depth_fallback.map(|(fallback_mean, fallback_var)| {
            if s.nv >= 2.0 {
                let nv = s.nv;
                mean[3] = s.sv[3] / nv;
                cov[3][3] = s.ssv[3][3] / nv - mean[3] * mean[3];
                for c in 0..3 {
                    let x = s.ssv[c][3] / nv - (s.sv[c] / nv) * mean[3];
                    cov[c][3] = x;
                    cov[3][c] = x;
                }
            } else {
                // No depth among these samples: depth is uninformative here.
                mean[3] = fallback_mean;
                cov[3][3] = fallback_var;
                for c in 0..3 {
                    cov[c][3] = 0.0;
                    cov[3][c] = 0.0;
                }
            }
            let (inv, logdet, used) = factor(&cov);
            cov = used;
            (inv, logdet)
        });
        if inv4.is_none() {
            mean[3] = f64::NAN;
        }
        Self {
            mean,
            cov,
            inv3,
            logdet3,
            inv4,
        }
    }

    /// Sum over the samples of `ln det + Mahalanobis^2`, from their statistics:
    /// `sum (z-mu)^T P (z-mu) = tr(P C)` with `C = SS - mu s^T - s mu^T + n mu mu^T`.
    fn cost2_of_stats(&self, s: &Stats) -> f64 {
        let mut total = 0.0;
        if s.ni > 0.0 {
            let p = precision(&self.inv3);
            let mut t = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    let c = s.ss_i(a, b) - self.mean[a] * s.si[b] - s.si[a] * self.mean[b]
                        + s.ni * self.mean[a] * self.mean[b];
                    t += p[a][b] * c;
                }
            }
            total += s.ni * self.logdet3 + t;
        }
        if s.nv > 0.0 {
            let (t, logdet) = match &self.inv4 {
                Some((inv, logdet)) => {
                    let p = precision(inv);
                    let mut t = 0.0;
                    for a in 0..4 {
                        for b in 0..4 {
                            let c = s.ss_v(a, b) - self.mean[a] * s.sv[b] - s.sv[a] * self.mean[b]
                                + s.nv * self.mean[a] * self.mean[b];
                            t += p[a][b] * c;
                        }
                    }
                    (t, *logdet)
                }
                None => {
                    let p = precision(&self.inv3);
                    let mut t = 0.0;
                    for a in 0..3 {
                        for b in 0..3 {
                            let c = s.ss_v(a, b) - self.mean[a] * s.sv[b] - s.sv[a] * self.mean[b]
                                + s.nv * self.mean[a] * self.mean[b];
                            t += p[a][b] * c;
                        }
                    }
                    (t, self.logdet3)
                }
            };
            total += s.nv * logdet + t;
        }
        total
    }
}

/// `P = L^-T L^-1` from the inverse Cholesky factor.
fn precision<const N: usize>(inv: &[[f64; N]; N]) -> [[f64; N]; N] {
    let mut p = [[0.0; N]; N];
    for a in 0..N {
        for b in 0..N {
            p[a][b] = (0..N).map(|k| inv[k][a] * inv[k][b]).sum();
        }
    }
    p
}

/// A Gaussian mixture: weights and components. Components with no sample have
/// weight 0 and are never chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    weights: Vec<f64>,
    /// `-ln weight` (infinite for an empty component).
    neg_log_w: Vec<f64>,
    components: Vec<Gaussian>,
}

impl Gmm {
    /// Fits a mixture of `k` components to samples (`[r, g, b, d]`, `d` NaN where
    /// there is no depth; a mixture models depth if any sample has it), given each
    /// sample's component. Degenerate covariances (few or identical samples) are
    /// regularised, never NaN.
    ///
    /// ```
    /// use grabcut::Gmm;
    /// let s = [[0.0, 0.0, 0.0, f32::NAN], [2.0, 1.0, 1.0, f32::NAN], [100.0, 90.0, 80.0, f32::NAN]];
    /// let g = Gmm::from_samples(&s, &[0, 0, 1], 2)?;
    /// assert_eq!(g.assign(&[1.0, 1.0, 1.0, f32::NAN]), 0);
    /// assert!(g.cost(&[1.0, 1.0, 1.0, f32::NAN]) < g.cost(&[50.0, 50.0, 50.0, f32::NAN]));
    /// # Ok::<(), grabcut::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] if the lengths differ, `k` is 0 or above
    /// 16, or a component index is `k` or more.
    pub fn from_samples(samples: &[Feature], assignment: &[u8], k: usize) -> crate::Result<Self> {
        let bad = |name, value| crate::Error::InvalidParameter { name, value };
        if samples.len() != assignment.len() {
            return Err(bad("assignment length", assignment.len() as f64));
        }
        if k == 0 || k > 16 {
            return Err(bad("components", k as f64));
        }
        let mut stats = vec![Stats::default(); k];
        let (mut s, mut ss, mut c) = (0.0f64, 0.0f64, 0.0f64);
        for (f, &a) in samples.iter().zip(assignment) {
            let a = usize::from(a);
            if a >= k {
                return Err(bad("component index", a as f64));
            }
            stats[a].add(f);
            if has_depth(f) {
                let d = f64::from(f[3]);
                s += d;
                ss += d * d;
                c += 1.0;
            }
        }
        let fallback = (c > 0.0).then(|| (s / c, (4.0 * (ss / c - (s / c).powi(2))).max(1.0)));
        Ok(Self::fit(&stats, None, fallback))
    }

    /// The smallest D_k of a sample (Eq. 3): its cost under the mixture's best
    /// component.
    #[must_use]
    pub fn cost(&self, sample: &Feature) -> f64 {
        self.best(sample).0
    }

    /// The component with the smallest D_k.
    #[must_use]
    pub fn assign(&self, sample: &Feature) -> usize {
        usize::from(self.best(sample).1)
    }

    /// `-ln sum_k pi_k N_k(z)`, the whole mixture's cost (OpenCV's t-link).
    #[must_use]
    pub fn mixture(&self, sample: &Feature) -> f64 {
        self.cost_and_component(sample, crate::DataTerm::Mixture).0
    }

    /// The number of components (empty ones included).
    #[must_use]
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// Whether the mixture has no component.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// Component weights pi_k.
    #[must_use]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The components.
    #[must_use]
    pub fn components(&self) -> &[Gaussian] {
        &self.components
    }

    /// Whether the model has a depth part.
    #[must_use]
    pub fn has_depth(&self) -> bool {
        self.components.iter().any(Gaussian::has_depth)
    }

    /// Eq. 3's D_k(z) for one component (infinite for an empty one).
    #[inline]
    pub(crate) fn component_cost(&self, k: usize, f: &Feature) -> f64 {
        if self.weights[k] <= 0.0 {
            return f64::INFINITY;
        }
        self.neg_log_w[k] + 0.5 * self.components[k].cost2(f)
    }

    /// The smallest D_k(z) and its k (the paper's assignment, -ln pi included).
    #[inline]
    pub(crate) fn best(&self, f: &Feature) -> (f64, u8) {
        let mut best = (f64::INFINITY, 0u8);
        for k in 0..self.components.len() {
            let d = self.component_cost(k, f);
            if d < best.0 {
                best = (d, k as u8);
            }
        }
        best
    }

    /// The region cost of a sample and its component under a data term: the
    /// best component's `D_k` and that `k`, or the mixture's cost and the most
    /// likely `k` (OpenCV's pair), from one evaluation of every component.
    #[inline]
    pub(crate) fn cost_and_component(&self, f: &Feature, term: crate::DataTerm) -> (f64, u8) {
        match term {
            crate::DataTerm::BestComponent => self.best(f),
            crate::DataTerm::Mixture => {
                let n = self.components.len().min(16);
                let mut costs = [f64::INFINITY; 16];
                let mut lo = f64::INFINITY;
                let mut likely = (f64::INFINITY, 0u8);
                for k in 0..n {
                    if self.weights[k] <= 0.0 {
                        continue;
                    }
                    let c2 = self.components[k].cost2(f);
                    if c2 < likely.0 {
                        likely = (c2, k as u8);
                    }
                    costs[k] = self.neg_log_w[k] + 0.5 * c2;
                    lo = lo.min(costs[k]);
                }
                if !lo.is_finite() {
                    return (lo, 0);
                }
                // -ln sum_k e^-c_k = lo - ln(1 + sum_{k != min} e^-(c_k - lo)). Terms
                // more than 36 above the smallest (e^-36 < 2.4e-16, below f64's
                // epsilon) vanish anyway; the rest are summed in f32, whose 1e-7
                // relative error is far below the capacities' 1e-3 resolution.
                let mut sum = 0.0f32;
                let mut skipped_min = false;
                for &c in &costs[..n] {
                    let d = c - lo;
                    if d == 0.0 && !skipped_min {
                        skipped_min = true;
                    } else if d < 36.0 {
                        sum += (-(d as f32)).exp();
                    }
                }
                if sum == 0.0 {
                    return (lo, likely.1);
                }
                (lo - f64::from(sum.ln_1p()), likely.1)
            }
        }
    }

    /// Fits a mixture from per-component statistics. With `previous`, a component
    /// keeps its previous Gaussian when that explains its samples better than the
    /// (regularised) refit, so the fit never raises the energy.
    pub(crate) fn fit(
        stats: &[Stats],
        previous: Option<&Gmm>,
        depth_fallback: Option<(f64, f64)>,
    ) -> Self {
        let total: f64 = stats.iter().map(Stats::count).sum::<f64>().max(1.0);
        let mut weights = Vec::with_capacity(stats.len());
        let mut components = Vec::with_capacity(stats.len());
        for (k, s) in stats.iter().enumerate() {
            weights.push(s.count() / total);
            let fresh = Gaussian::fit(s, depth_fallback);
            let chosen = match previous.and_then(|p| p.components.get(k)) {
                Some(old) if s.count() > 0.0 && old.cost2_of_stats(s) < fresh.cost2_of_stats(s) => {
                    old.clone()
                }
                _ => fresh,
            };
            components.push(chosen);
        }
        let neg_log_w = weights
            .iter()
            .map(|&w| if w > 0.0 { -w.ln() } else { f64::INFINITY })
            .collect();
        Self {
            weights,
            neg_log_w,
            components,
        }
    }

    /// Sum of D_k over the samples summarised by `stats` (the region term of the
    /// samples, Eq. 2), without touching a pixel.
    #[cfg(test)]
    pub(crate) fn cost_of_stats(&self, stats: &[Stats]) -> f64 {
        let mut e = 0.0;
        for (k, s) in stats.iter().enumerate() {
            if s.count() > 0.0 {
                e += s.count() * self.neg_log_w[k] + 0.5 * self.components[k].cost2_of_stats(s);
            }
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats_of(points: &[Feature]) -> Stats {
        let mut s = Stats::default();
        points.iter().for_each(|p| s.add(p));
        s
    }

    #[test]
    fn stats_cost_equals_per_sample_sum() {
        let pts: Vec<Feature> = (0..40)
            .map(|i| {
                let x = i as f32;
                [
                    x,
                    2.0 * x + (i % 3) as f32,
                    100.0 - x * 0.5 + (i % 5) as f32,
                    if i % 4 == 0 {
                        f32::NAN
                    } else {
                        3.0 * x + (i % 7) as f32
                    },
                ]
            })
            .collect();
        let s = stats_of(&pts);
        for fallback in [None, Some((50.0, 100.0))] {
            let g = Gmm::fit(std::slice::from_ref(&s), None, fallback);
            let direct: f64 = pts.iter().map(|p| g.component_cost(0, p)).sum();
            let from_stats = g.cost_of_stats(std::slice::from_ref(&s));
            assert!(
                (direct - from_stats).abs() < 1e-6 * direct.abs().max(1.0),
                "{direct} vs {from_stats}"
            );
        }
    }

    #[test]
    fn a_weighted_sample_counts_as_its_copies() {
        let (a, b) = ([10.0, 20.0, 30.0, f32::NAN], [1.0, 2.0, 3.0, 4.0]);
        let mut w = Stats::default();
        w.add_weighted(&a, 3.0);
        w.add_weighted(&b, 2.0);
        assert_eq!(w, stats_of(&[a, a, a, b, b]));
    }

    #[test]
    fn identical_samples_are_regularised_not_nan() {
        let pts = vec![[7.0f32, 7.0, 7.0, f32::NAN]; 10];
        let g = Gmm::fit(&[stats_of(&pts)], None, None);
        let c = g.component_cost(0, &pts[0]);
        assert!(c.is_finite());
        let one = Gmm::fit(&[stats_of(&pts[..1])], None, Some((0.0, 1.0)));
        assert!(one.component_cost(0, &[7.0, 7.0, 7.0, 3.0]).is_finite());
        let empty = Gmm::fit(&[Stats::default()], None, None);
        assert_eq!(empty.best(&pts[0]).0, f64::INFINITY);
    }

    #[test]
    fn mixture_cost_is_below_best_component() {
        let a = stats_of(&[
            [0.0, 0.0, 0.0, f32::NAN],
            [2.0, 1.0, 0.0, f32::NAN],
            [1.0, 3.0, 1.0, f32::NAN],
        ]);
        let b = stats_of(&[
            [10.0, 10.0, 10.0, f32::NAN],
            [12.0, 11.0, 9.0, f32::NAN],
            [9.0, 13.0, 11.0, f32::NAN],
        ]);
        let g = Gmm::fit(&[a, b], None, None);
        let z = [5.0, 5.0, 5.0, f32::NAN];
        assert!(g.mixture(&z) <= g.best(&z).0);
    }
}
