//! The boundary term's pair weights (Eq. 4-5), computed once per segmentation.
//!
//! `V` charges `gamma / dist(m, n) * exp(-beta ||z_m - z_n||^2)` for every
//! neighbour pair with different labels. The graph's n-links and every
//! iteration's energy read the same weights, so the pairs that can change (those
//! with a pixel in the box) are computed once, up front and in parallel, and
//! the loops that read them walk rows, so no pixel index is ever divided.

use crate::feature::{Feature, has_depth};
use crate::parallel::{for_chunks_mut, map_chunks, row_runs};
use crate::segment::{GrabCutParams, Neighbourhood, Rect};

/// Neighbour steps `(dx, dy, 1/distance)`: the "forward" half of the
/// neighbourhood; each unordered pair appears once.
pub(crate) fn forward_steps(n: Neighbourhood) -> &'static [(i64, i64, f64)] {
    const S: f64 = std::f64::consts::FRAC_1_SQRT_2;
    match n {
        Neighbourhood::Four => &[(1, 0, 1.0), (0, 1, 1.0)],
        Neighbourhood::Eight => &[(1, 0, 1.0), (0, 1, 1.0), (1, 1, S), (-1, 1, S)],
    }
}

/// The neighbour of `(x, y)` along a forward step, if it is in a `w` x `h`
/// image (forward steps never go up, and go left by at most one).
#[inline]
pub(crate) fn step(
    x: usize,
    y: usize,
    (dx, dy): (i64, i64),
    w: usize,
    h: usize,
) -> Option<(usize, usize)> {
    let nx = x.wrapping_add_signed(dx as isize);
    let ny = y + dy as usize;
    (nx < w && ny < h).then_some((nx, ny))
}

/// Squared feature difference for the boundary term.
#[inline]
fn pair_dist2(a: &Feature, b: &Feature, use_depth: bool) -> f64 {
    let mut s = 0.0;
    for c in 0..3 {
        let d = f64::from(a[c]) - f64::from(b[c]);
        s += d * d;
    }
    if use_depth && has_depth(a) && has_depth(b) {
        let d = f64::from(a[3]) - f64::from(b[3]);
        s += d * d;
    }
    s
}

/// The boundary weights of Eq. 4, with beta from the whole image (Eq. 5). Only
/// the pairs starting in `region` (the free box grown by a pixel, which holds
/// every pair with a pixel in the box) are stored; any other pair's weight is
/// computed when asked: the energy needs it only where two fixed labels differ.
pub(crate) struct Weights {
    beta: f64,
    gamma: f64,
    depth_pairs: bool,
    steps: &'static [(i64, i64, f64)],
    width: usize,
    height: usize,
    region: Rect,
    /// Per pixel of `region` (row-major) and forward step; 0 past the border.
    stored: Vec<[f64; 4]>,
}

impl Weights {
    pub(crate) fn new(
        features: &[Feature],
        width: u32,
        height: u32,
        p: &GrabCutParams,
        use_depth: bool,
        region: Option<Rect>,
    ) -> Self {
        let steps = forward_steps(p.neighbourhood);
        let depth_pairs = use_depth && p.depth_in_boundary;
        let (w, h) = (width as usize, height as usize);
        // Eq. 5: the mean squared difference over every forward pair, summed
        // chunk by chunk in order.
        let parts = map_chunks(w * h, |a, b| {
            let (mut sum, mut count) = (0.0f64, 0u64);
            for (r0, r1) in row_runs(a, b, w, None) {
                let y = r0 / w;
                for i in r0..r1 {
                    for &(dx, dy, _) in steps {
                        if let Some((nx, ny)) = step(i - y * w, y, (dx, dy), w, h) {
                            sum += pair_dist2(&features[i], &features[ny * w + nx], depth_pairs);
                            count += 1;
                        }
                    }
                }
            }
            (sum, count)
        });
        let (sum, count) = parts
            .into_iter()
            .fold((0.0, 0u64), |(s, c), (ps, pc)| (s + ps, c + pc));
        let beta = if sum > f64::EPSILON && count > 0 {
            1.0 / (2.0 * sum / count as f64)
        } else {
            0.0
        };
        let mut weights = Self {
            beta,
            gamma: p.gamma,
            depth_pairs,
            steps,
            width: w,
            height: h,
            region: region.unwrap_or(Rect::new(0, 0, 0, 0)),
            stored: Vec::new(),
        };
        let r = weights.region;
        let rw = r.width as usize;
        let mut stored = vec![[0.0; 4]; rw * r.height as usize];
        for_chunks_mut(&mut stored, |start, out| {
            for (q0, q1) in row_runs(start, start + out.len(), rw, None) {
                let (x0, y) = (r.x as usize + q0 % rw, r.y as usize + q0 / rw);
                for (x, o) in (x0..).zip(&mut out[q0 - start..q1 - start]) {
                    for (s, v) in o.iter_mut().enumerate().take(steps.len()) {
                        *v = weights.compute(features, x, y, s);
                    }
                }
            }
        });
        weights.stored = stored;
        weights
    }

    /// The weight of the pair (`(x, y)`, its neighbour along forward step `s`);
    /// 0 if the neighbour is outside the image.
    fn compute(&self, features: &[Feature], x: usize, y: usize, s: usize) -> f64 {
        let (dx, dy, inv_dist) = self.steps[s];
        let Some((nx, ny)) = step(x, y, (dx, dy), self.width, self.height) else {
            return 0.0;
        };
        let (i, j) = (y * self.width + x, ny * self.width + nx);
        let d = pair_dist2(&features[i], &features[j], self.depth_pairs);
        self.gamma * inv_dist * (-self.beta * d).exp()
    }

    /// The stored weights of the pairs starting at `(x, y)`, which must be in
    /// the region, one per forward step.
    #[inline]
    pub(crate) fn at(&self, x: usize, y: usize) -> &[f64; 4] {
        let r = &self.region;
        debug_assert!(x.wrapping_sub(r.x as usize) < r.width as usize);
        &self.stored[(y - r.y as usize) * r.width as usize + (x - r.x as usize)]
    }

    /// The weight of the pair (`(x, y)`, its neighbour along forward step `s`).
    #[inline]
    pub(crate) fn of(&self, features: &[Feature], x: usize, y: usize, s: usize) -> f64 {
        let r = &self.region;
        let (rx, ry) = (x.wrapping_sub(r.x as usize), y.wrapping_sub(r.y as usize));
        if rx < r.width as usize && ry < r.height as usize {
            self.stored[ry * r.width as usize + rx][s]
        } else {
            self.compute(features, x, y, s)
        }
    }
}
