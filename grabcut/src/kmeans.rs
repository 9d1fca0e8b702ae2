//! k-means for low-dimensional features (colour, colour + depth), seeded by
//! k-means++ (Arthur & Vassilvitskii 2007) from a caller's seed.
//!
//! A missing depth (NaN) is left out of a point's distances and out of the
//! centres' depth means, so colour-only pixels still cluster by colour.

use crate::feature::{Feature, dist2, has_depth};
use crate::parallel::{for_chunks_mut, map_chunks_mut};
use crate::rng::SplitMix64;
use crate::simd::{BATCH, mask, planes, select, select_u32, with_avx2};

/// k-means options.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct KMeansParams {
    /// Number of clusters (at most the number of points is used).
    pub k: usize,
    /// Lloyd iterations at most.
    pub max_iterations: usize,
    /// Stop when no centre moves more than this (feature units).
    pub tolerance: f64,
    /// Seed of the k-means++ draws.
    pub seed: u64,
}

impl Default for KMeansParams {
    /// OpenCV's choice for GrabCut: 5 clusters, 10 iterations.
    fn default() -> Self {
        Self {
            k: 5,
            max_iterations: 10,
            tolerance: 1e-3,
            seed: 0,
        }
    }
}

/// Clusters `points` (`[r, g, b, d]`, `d` NaN where there is no depth); returns
/// each point's cluster in `0..k'`, where `k'` is at most `params.k` (and 255),
/// and at most the number of distinct points. No cluster is empty. The same
/// points and seed give the same clusters. An empty input gives an empty result.
///
/// ```
/// use grabcut::kmeans::{kmeans, KMeansParams};
/// let pts = [[0.0, 0.0, 0.0, f32::NAN], [1.0, 0.0, 0.0, f32::NAN], [90.0, 90.0, 90.0, f32::NAN]];
/// let mut p = KMeansParams::default();
/// p.k = 2;
/// let l = kmeans(&pts, &p);
/// assert_eq!(l[0], l[1]);
/// assert_ne!(l[0], l[2]);
/// ```
#[must_use]
pub fn kmeans(points: &[Feature], params: &KMeansParams) -> Vec<u8> {
    let n = points.len();
    if n == 0 || params.k == 0 {
        return vec![0; n];
    }
    let k = params.k.min(n).min(255);
    let mut rng = SplitMix64::new(params.seed);
    // k-means++: first centre uniform, then each new one with probability
    // proportional to the squared distance to the nearest chosen centre.
    let mut centres: Vec<Feature> = vec![points[(rng.next_u64() % n as u64) as usize]];
    // Distances to the nearest centre: to the first, as `lower_nearest` from
    // infinity (the same bits as `dist2`, vectorised).
    let mut nearest = vec![f64::INFINITY; n];
    let lower = |nearest: &mut [f64], c: &Feature| {
        for_chunks_mut(nearest, |start, out| {
            with_avx2(
                #[inline(always)]
                || lower_nearest(&points[start..start + out.len()], c, out),
            );
        });
    };
    lower(&mut nearest, &centres[0]);
    while centres.len() < k {
        let total: f64 = nearest.iter().sum();
        if total <= 0.0 {
            break; // every point coincides with a centre: fewer distinct points than k
        }
        let mut r = rng.next_f64() * total;
        let mut pick = n - 1;
        for (i, &d) in nearest.iter().enumerate() {
            if r < d {
                pick = i;
                break;
            }
            r -= d;
        }
        let c = points[pick];
        lower(&mut nearest, &c);
        centres.push(c);
    }
    let mut labels = vec![0u8; n];
    // Assignment, and each chunk's sums for the update while it is in cache.
    let assign = |labels: &mut [u8], centres: &[Feature]| {
        map_chunks_mut(labels, |start, out| {
            let points = &points[start..start + out.len()];
            with_avx2(
                #[inline(always)]
                || {
                    for (l, p) in out.chunks_mut(BATCH).zip(points.chunks(BATCH)) {
                        nearest_centres(p, centres, l);
                    }
                },
            );
            ClusterSums::of(points, out, centres.len())
        })
    };
    for _ in 0..params.max_iterations.max(1) {
        let sums = assign(&mut labels, &centres);
        let moved = update_centres(sums, &mut centres);
        if moved <= params.tolerance {
            break;
        }
    }
    // Final assignment, then drop empty clusters (relabelled densely); its
    // sums give the clusters' sizes.
    let mut count = vec![0usize; centres.len()];
    for part in assign(&mut labels, &centres) {
        for (c, pn) in count.iter_mut().zip(&part.n) {
            *c += pn;
        }
    }
    let mut remap = vec![0u8; centres.len()];
    let mut next = 0u8;
    for (c, r) in count.iter().zip(remap.iter_mut()) {
        *r = next;
        if *c > 0 {
            next += 1;
        }
    }
    labels.iter_mut().for_each(|l| *l = remap[*l as usize]);
    labels
}

/// The nearest centre of each of up to [`BATCH`] points, centre by centre over
/// the batch so that the loop vectorises. f32 is plenty to pick the nearest
/// centre; depth counts where both the point and the centre have it.
#[allow(clippy::needless_range_loop)] // lanes of fixed-size arrays
#[inline(always)]
fn nearest_centres(points: &[Feature], centres: &[Feature], out: &mut [u8]) {
    let z = planes(points);
    let mut best = [f32::INFINITY; BATCH];
    let mut arg = [0u32; BATCH];
    for (j, c) in centres.iter().enumerate() {
        for l in 0..BATCH {
            let (a, b, e, w) = (
                z[0][l] - c[0],
                z[1][l] - c[1],
                z[2][l] - c[2],
                z[3][l] - c[3],
            );
            // A missing depth on either side makes `w` NaN: left out.
            let d = a * a + b * b + e * e + select(mask(w.is_nan()), 0.0, w * w);
            let better = mask(d < best[l]);
            best[l] = select(better, d, best[l]);
            arg[l] = select_u32(better, j as u32, arg[l]);
        }
    }
    for (o, &a) in out.iter_mut().zip(&arg) {
        *o = a as u8;
    }
}

/// Lowers each point's squared distance to its nearest centre, `nearest`, to
/// its distance to the new centre `c` where that is smaller: [`dist2`] written
/// without a branch, so that it vectorises (same operations, same results).
#[inline(always)]
fn lower_nearest(points: &[Feature], c: &Feature, nearest: &mut [f64]) {
    for (best, p) in nearest.iter_mut().zip(points) {
        let mut s = 0.0f64;
        for k in 0..3 {
            let d = f64::from(p[k]) - f64::from(c[k]);
            s += d * d;
        }
        // NaN exactly when either depth is missing: then left out.
        let e = f64::from(p[3]) - f64::from(c[3]);
        let with_depth = s + e * e;
        let d = f64::from_bits(select64(!(e * e).is_nan(), with_depth, s));
        *best = f64::from_bits(select64(d < *best, d, *best));
    }
}

/// The bits of `a` if `c`, else of `b`, without a branch.
#[inline(always)]
fn select64(c: bool, a: f64, b: f64) -> u64 {
    let m = u64::from(c).wrapping_neg();
    (a.to_bits() & m) | (b.to_bits() & !m)
}

/// Per-cluster sums of one chunk of points: colour sums and counts, depth sums
/// and counts over the points that have a depth.
struct ClusterSums {
    sum: Vec<[f64; 4]>,
    n: Vec<usize>,
    nd: Vec<usize>,
}

impl ClusterSums {
    fn of(points: &[Feature], labels: &[u8], k: usize) -> Self {
        let mut s = Self {
            sum: vec![[0.0; 4]; k],
            n: vec![0; k],
            nd: vec![0; k],
        };
        for (p, &l) in points.iter().zip(labels) {
            let j = l as usize;
            for (acc, &v) in s.sum[j][..3].iter_mut().zip(&p[..3]) {
                *acc += f64::from(v);
            }
            s.n[j] += 1;
            if has_depth(p) {
                s.sum[j][3] += f64::from(p[3]);
                s.nd[j] += 1;
            }
        }
        s
    }
}

/// Moves each centre to the mean of its points (depth mean over points with a
/// depth), from the chunks' sums added in chunk order (the same with any thread
/// count); returns the largest move. Empty clusters keep their centre.
fn update_centres(parts: Vec<ClusterSums>, centres: &mut [Feature]) -> f64 {
    let k = centres.len();
    let mut total = ClusterSums {
        sum: vec![[0.0; 4]; k],
        n: vec![0; k],
        nd: vec![0; k],
    };
    for p in parts {
        for j in 0..k {
            for c in 0..4 {
                total.sum[j][c] += p.sum[j][c];
            }
            total.n[j] += p.n[j];
            total.nd[j] += p.nd[j];
        }
    }
    let (sum, n, nd) = (total.sum, total.n, total.nd);
    let mut moved = 0.0f64;
    for j in 0..k {
        if n[j] == 0 {
            continue;
        }
        let old = centres[j];
        for c in 0..3 {
            centres[j][c] = (sum[j][c] / n[j] as f64) as f32;
        }
        centres[j][3] = if nd[j] > 0 {
            (sum[j][3] / nd[j] as f64) as f32
        } else {
            f32::NAN
        };
        moved = moved.max(dist2(&old, &centres[j]).sqrt());
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separates_two_blobs_and_is_deterministic() {
        let mut pts = Vec::new();
        for i in 0..50 {
            let e = (i % 7) as f32;
            pts.push([10.0 + e, 10.0, 10.0, f32::NAN]);
            pts.push([200.0 - e, 190.0, 180.0, f32::NAN]);
        }
        let p = KMeansParams {
            k: 2,
            ..KMeansParams::default()
        };
        let l = kmeans(&pts, &p);
        assert_eq!(l, kmeans(&pts, &p));
        for pair in l.chunks(2) {
            assert_ne!(pair[0], pair[1]);
        }
        assert!(l.iter().step_by(2).all(|&x| x == l[0]));
    }

    /// The branch-free seeding update equals `dist2` bit for bit, with and
    /// without depth on either side.
    #[test]
    fn seeding_update_equals_dist2() {
        let mut s = crate::rng::SplitMix64::new(9);
        let pts: Vec<Feature> = (0..1000)
            .map(|i| {
                let mut v = || (s.next_f64() * 255.0) as f32;
                [v(), v(), v(), if i % 3 == 0 { f32::NAN } else { v() * 3.7 }]
            })
            .collect();
        for c in [[10.0, 200.0, 30.5, 400.25], [1.0, 2.0, 3.0, f32::NAN]] {
            let mut nearest = vec![5000.0f64; pts.len()];
            with_avx2(|| lower_nearest(&pts, &c, &mut nearest));
            for (p, &n) in pts.iter().zip(&nearest) {
                let d = dist2(p, &c);
                assert_eq!(n.to_bits(), if d < 5000.0 { d } else { 5000.0 }.to_bits());
            }
        }
    }

    #[test]
    fn fewer_distinct_points_than_k() {
        let pts = vec![[5.0, 5.0, 5.0, f32::NAN]; 10];
        let l = kmeans(&pts, &KMeansParams::default());
        assert!(l.iter().all(|&x| x == 0));
        assert!(kmeans(&[], &KMeansParams::default()).is_empty());
    }
}
