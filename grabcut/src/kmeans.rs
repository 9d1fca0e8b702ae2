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
    cluster(points, None, params)
}

/// [`kmeans`] of the points `copies` lists (indices into `points`, one per
/// copy, in order: a palette of distinct colours and the entry of each
/// pixel), computed once per distinct point with its number of copies as a
/// weight; returns a cluster per entry of `points`, each of which should have
/// a copy (one without takes a label, but it may name a cluster dropped as
/// empty). The k-means++ draws run over the copies in
/// order, so the seeds are those of [`kmeans`] of the gathered copies, bit for
/// bit; the Lloyd sums are the same up to the order of floating-point sums.
///
/// # Panics
/// If a copy's index is not below `points.len()`.
#[must_use]
pub(crate) fn kmeans_copies(points: &[Feature], copies: &[u32], params: &KMeansParams) -> Vec<u8> {
    cluster(points, Some(copies), params)
}

fn cluster(points: &[Feature], copies: Option<&[u32]>, params: &KMeansParams) -> Vec<u8> {
    let n = points.len();
    let weights = copies.map(|c| {
        let mut w = vec![0u32; n];
        c.iter().for_each(|&e| w[e as usize] += 1);
        w
    });
    let weights = weights.as_deref();
    let n_copies = copies.map_or(n, <[u32]>::len);
    let distinct = weights.map_or(n, |w| w.iter().filter(|&&v| v > 0).count());
    if n_copies == 0 || params.k == 0 {
        return vec![0; n];
    }
    let copy = |j: usize| copies.map_or(j, |c| c[j] as usize);
    let k = params.k.min(distinct).min(255);
    let mut rng = SplitMix64::new(params.seed);
    // k-means++ over the copies: the first centre uniform, then each new one
    // with probability proportional to the squared distance to the nearest
    // chosen centre.
    let first = copy((rng.next_u64() % n_copies as u64) as usize);
    let mut centres: Vec<Feature> = vec![points[first]];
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
        let total: f64 = match copies {
            None => nearest.iter().sum(),
            Some(c) => c.iter().map(|&e| nearest[e as usize]).sum(),
        };
        if total <= 0.0 {
            break; // every point coincides with a centre: fewer distinct points than k
        }
        let mut r = rng.next_f64() * total;
        let mut pick = copy(n_copies - 1);
        for j in 0..n_copies {
            let d = nearest[copy(j)];
            if r < d {
                pick = copy(j);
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
            let w = weights.map(|w| &w[start..start + out.len()]);
            ClusterSums::of(points, w, out, centres.len())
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
    /// The sums of `points` (each `weights[i]` times, once without weights)
    /// by label.
    fn of(points: &[Feature], weights: Option<&[u32]>, labels: &[u8], k: usize) -> Self {
        let mut s = Self {
            sum: vec![[0.0; 4]; k],
            n: vec![0; k],
            nd: vec![0; k],
        };
        for (i, (p, &l)) in points.iter().zip(labels).enumerate() {
            let j = l as usize;
            let (w, m) = weights.map_or((1.0, 1), |w| (f64::from(w[i]), w[i] as usize));
            for (acc, &v) in s.sum[j][..3].iter_mut().zip(&p[..3]) {
                *acc += f64::from(v) * w;
            }
            s.n[j] += m;
            if has_depth(p) {
                s.sum[j][3] += f64::from(p[3]) * w;
                s.nd[j] += m;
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

    /// Clustering the distinct points with their copies listed is clustering
    /// the copies: the same seeds (the draws run over the copies), and on
    /// three far-apart blobs the same groups.
    #[test]
    fn distinct_points_with_copies_cluster_as_the_copies() {
        let mut s = crate::rng::SplitMix64::new(3);
        let pts: Vec<Feature> = (0..300)
            .map(|i| {
                let base = [20.0, 120.0, 230.0][i % 3];
                let mut v = || base + (s.next_f64() * 8.0) as f32;
                [v(), v(), v(), f32::NAN]
            })
            .collect();
        // Each point 1-5 times, the copies shuffled; one point has none.
        let mut copies: Vec<u32> = (1..pts.len() as u32)
            .flat_map(|i| std::iter::repeat_n(i, 1 + i as usize % 5))
            .collect();
        for i in (1..copies.len()).rev() {
            copies.swap(i, (s.next_u64() % (i as u64 + 1)) as usize);
        }
        let gathered: Vec<Feature> = copies.iter().map(|&e| pts[e as usize]).collect();
        for seed in 0..4 {
            let p = KMeansParams {
                k: 3,
                seed,
                ..KMeansParams::default()
            };
            let lw = kmeans_copies(&pts, &copies, &p);
            let lc = kmeans(&gathered, &p);
            for (j, &e) in copies.iter().enumerate() {
                for (jj, &ee) in copies.iter().enumerate().step_by(7) {
                    let same = lw[e as usize] == lw[ee as usize];
                    assert_eq!(same, lc[j] == lc[jj], "seed {seed}: copies {j}, {jj}");
                }
            }
            assert!(lc.iter().any(|&l| l != lc[0]), "the blobs were separated");
        }
        // No clusters in the data, one Lloyd step: any other seed would show.
        let noise: Vec<Feature> = (0..400)
            .map(|_| {
                let mut v = || (s.next_f64() * 255.0) as f32;
                [v(), v(), v(), f32::NAN]
            })
            .collect();
        let copies: Vec<u32> = (0..2000).map(|_| (s.next_u64() % 400) as u32).collect();
        let gathered: Vec<Feature> = copies.iter().map(|&e| noise[e as usize]).collect();
        let p = KMeansParams {
            k: 5,
            max_iterations: 1,
            seed: 5,
            ..KMeansParams::default()
        };
        let (lw, lc) = (kmeans_copies(&noise, &copies, &p), kmeans(&gathered, &p));
        assert!(copies.iter().zip(&lc).all(|(&e, &l)| lw[e as usize] == l));
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let p = KMeansParams::default();
        assert_eq!(kmeans_copies(&pts, &all, &p), kmeans(&pts, &p));
    }

    #[test]
    fn fewer_distinct_points_than_k() {
        let pts = vec![[5.0, 5.0, 5.0, f32::NAN]; 10];
        let l = kmeans(&pts, &KMeansParams::default());
        assert!(l.iter().all(|&x| x == 0));
        assert!(kmeans(&[], &KMeansParams::default()).is_empty());
    }
}
