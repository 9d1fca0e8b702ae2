//! Global thresholds: computing a level, kept apart from applying it.
//!
//! * [`iterative_level`]: the paper's rule (Eq. 9-11), the ISODATA iteration of
//!   Ridler & Calvard started from the midpoint of the grey range.
//! * [`otsu_level`]: Otsu's between-class-variance maximum, as an alternative.
//! * [`threshold`], [`threshold_into`], [`threshold_mut`]: apply a level,
//!   255 where `g > level`, 0 elsewhere.
//!
//! # The paper's rule and scikit-image's `threshold_isodata`
//! Both look for a fixed point of `f(T) = (mean{g <= T} + mean{g > T}) / 2`.
//! scikit-image evaluates `f` at every level and returns the *lowest* fixed point;
//! the paper iterates `T <- f(T)` from `T0 = (gmax + gmin) / 2` and returns the
//! fixed point that this iteration reaches. When the histogram has more than one
//! fixed point the two can differ (on segmented images with a black background,
//! usually by one grey level, occasionally by a lot). We implement the paper's.

use std::ops::{Deref, DerefMut};

use image::{GrayImage, ImageBuffer, Luma};

use crate::error::{Error, Result, check_size};
use crate::histogram::Histogram;

/// The outcome of [`iterative_level`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeThreshold {
    /// The threshold `T` as a real number (the paper's Eq. 11 has no rounding).
    /// It lies in `[gmin, gmax]`.
    pub threshold: f64,
    /// The integer level that gives the same partition: `g > threshold`
    /// exactly when `g > level` (`level = floor(threshold)`).
    pub level: u8,
    /// How many times Eq. 11 was evaluated (0 for a single-level histogram).
    pub iterations: u32,
}

/// The paper's iterative threshold (Eq. 9-11).
///
/// `T0 = (gmax + gmin) / 2`; the background is `g <= T`, the foreground `g > T`;
/// then `T = (mean of the background + mean of the foreground) / 2`, repeated
/// until `T` no longer changes. `T` is real (`f64`) throughout; means are
/// computed from exact integer sums, so the result is reproducible bit for bit.
///
/// A histogram with a single grey level `g` gives `T = g` after 0 iterations
/// (everything is background, nothing is above `T`).
///
/// # Termination
/// Let `f(t) = (m_lo(t) + m_hi(t)) / 2` for `t` in `[gmin, gmax)`. Raising `t`
/// moves values larger than every background value into the background, and the
/// smallest foreground values out of the foreground, so both means can only grow:
/// `f` is non-decreasing. Then the sequence `T_{k+1} = f(T_k)` is monotone
/// (if `T_1 >= T_0`, `T_2 = f(T_1) >= f(T_0) = T_1`, and so on; likewise
/// downwards). `f(t)` depends on `t` only through the partition, i.e. through
/// `floor(t)`, so it takes at most 256 distinct values, and a monotone sequence in
/// a finite set is eventually constant: the loop stops after at most 256
/// evaluations. Both sides stay non-empty: `m_lo <= floor(t) < gmax` and
/// `m_hi <= gmax` give `f(t) < gmax`, and `f(t) >= gmin`. The loop below also has a
/// hard bound of 256 iterations as a guard.
///
/// # Errors
/// [`Error::EmptyHistogram`] if the histogram counts nothing.
///
/// ```
/// use binarize::{Histogram, iterative_level};
/// // Two clusters, at 10 and 200: T0 = 105, the means are 10 and 200, T = 105.
/// let h = Histogram::from_values([10u8, 10, 10, 200, 200]);
/// let t = iterative_level(&h)?;
/// assert_eq!(t.threshold, 105.0);
/// assert_eq!(t.level, 105);
/// # Ok::<(), binarize::Error>(())
/// ```
pub fn iterative_level(histogram: &Histogram) -> Result<IterativeThreshold> {
    let (Some(gmin), Some(gmax)) = (histogram.min_level(), histogram.max_level()) else {
        return Err(Error::EmptyHistogram);
    };
    if gmin == gmax {
        return Ok(IterativeThreshold {
            threshold: f64::from(gmin),
            level: gmin,
            iterations: 0,
        });
    }
    // Eq. 9.
    let mut t = (f64::from(gmin) + f64::from(gmax)) / 2.0;
    let mut iterations = 0;
    while iterations < 256 {
        // floor(t) is in [gmin, gmax): both sides below are non-empty.
        let level = t.floor() as u8;
        let (n_lo, s_lo) = histogram.count_and_sum(gmin, level);
        let (n_hi, s_hi) = histogram.count_and_sum(level + 1, gmax);
        debug_assert!(n_lo > 0 && n_hi > 0);
        // Eq. 10 (the two class means) and Eq. 11.
        let next = (s_lo as f64 / n_lo as f64 + s_hi as f64 / n_hi as f64) / 2.0;
        iterations += 1;
        if next == t {
            break;
        }
        t = next;
    }
    Ok(IterativeThreshold {
        threshold: t,
        level: t.floor() as u8,
        iterations,
    })
}

/// Otsu's threshold: the level `t` maximising the between-class variance of the
/// partition `g <= t` / `g > t`. Ties go to the lowest such level. A single-level
/// histogram gives that level.
///
/// # Errors
/// [`Error::EmptyHistogram`] if the histogram counts nothing.
///
/// ```
/// use binarize::{Histogram, otsu_level};
/// let h = Histogram::from_values([10u8, 10, 12, 200, 201]);
/// let t = otsu_level(&h)?;
/// assert!((12..200).contains(&t));
/// # Ok::<(), binarize::Error>(())
/// ```
pub fn otsu_level(histogram: &Histogram) -> Result<u8> {
    let (Some(gmin), Some(gmax)) = (histogram.min_level(), histogram.max_level()) else {
        return Err(Error::EmptyHistogram);
    };
    if gmin == gmax {
        return Ok(gmin);
    }
    let counts = histogram.counts();
    let total = histogram.total() as f64;
    let sum_all: f64 = counts
        .iter()
        .enumerate()
        .map(|(g, &c)| g as f64 * c as f64)
        .sum();
    let (mut n_lo, mut s_lo) = (0.0f64, 0.0f64);
    let (mut best, mut best_level) = (-1.0f64, gmin);
    // Only levels in [gmin, gmax) split the histogram into two non-empty sides.
    for t in gmin..gmax {
        let c = counts[usize::from(t)] as f64;
        n_lo += c;
        s_lo += f64::from(t) * c;
        let n_hi = total - n_lo;
        // sigma_b^2 * N^2 = (m_lo N - s_lo N)^2 / (n_lo n_hi), in a form free of
        // cancellation: (s_lo * N - sum_all * n_lo)^2 / (n_lo * n_hi).
        let d = s_lo * total - sum_all * n_lo;
        let between = d * d / (n_lo * n_hi);
        if between > best {
            best = between;
            best_level = t;
        }
    }
    Ok(best_level)
}

/// Applies a level: 255 where `g > level`, 0 elsewhere.
///
/// ```
/// use image::GrayImage;
/// let img = GrayImage::from_raw(3, 1, vec![5, 6, 7]).unwrap();
/// assert_eq!(binarize::threshold(&img, 5).into_raw(), vec![0, 255, 255]);
/// ```
#[must_use]
pub fn threshold<C>(image: &ImageBuffer<Luma<u8>, C>, level: u8) -> GrayImage
where
    C: Deref<Target = [u8]>,
{
    let mut out = GrayImage::new(image.width(), image.height());
    apply(image.as_raw(), out.as_mut(), image.width(), level);
    out
}

/// Applies a level into a caller's buffer.
///
/// # Errors
/// [`Error::DimensionMismatch`] if `out` is not the size of `image`.
pub fn threshold_into<C, D>(
    image: &ImageBuffer<Luma<u8>, C>,
    level: u8,
    out: &mut ImageBuffer<Luma<u8>, D>,
) -> Result<()>
where
    C: Deref<Target = [u8]>,
    D: DerefMut<Target = [u8]>,
{
    check_size(image.dimensions(), out.dimensions())?;
    let width = out.width();
    apply(image.as_raw(), out.as_mut(), width, level);
    Ok(())
}

/// Applies a level in place.
pub fn threshold_mut<D>(image: &mut ImageBuffer<Luma<u8>, D>, level: u8)
where
    D: DerefMut<Target = [u8]>,
{
    let (width, height) = image.dimensions();
    let n = width as usize * height as usize;
    let buf = &mut image.as_mut()[..n];
    let row = |r: &mut [u8]| {
        for g in r {
            *g = if *g > level { 255 } else { 0 };
        }
    };
    for_rows_mut(buf, width as usize, row);
}

fn apply(src: &[u8], dst: &mut [u8], width: u32, level: u8) {
    let width = width as usize;
    let n = dst.len();
    let src = &src[..n];
    if width == 0 || n == 0 {
        return;
    }
    let row = |(s, d): (&[u8], &mut [u8])| {
        for (g, o) in s.iter().zip(d.iter_mut()) {
            *o = if *g > level { 255 } else { 0 };
        }
    };
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        src.par_chunks(width)
            .zip(dst.par_chunks_mut(width))
            .with_min_len(256)
            .for_each(row);
    }
    #[cfg(not(feature = "rayon"))]
    src.chunks(width).zip(dst.chunks_mut(width)).for_each(row);
}

fn for_rows_mut(buf: &mut [u8], width: usize, row: impl Fn(&mut [u8]) + Sync + Send) {
    if width == 0 || buf.is_empty() {
        return;
    }
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        buf.par_chunks_mut(width).with_min_len(256).for_each(row);
    }
    #[cfg(not(feature = "rayon"))]
    buf.chunks_mut(width).for_each(row);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_iteration() {
        // Levels 0 (x4), 100 (x1), 110 (x1), 250 (x2).
        // T0 = 125: lo = {0,0,0,0,100,110} mean 35, hi = {250,250} mean 250 -> T1 = 142.5
        // T1 = 142.5: same partition -> T2 = 142.5, stop.
        let h = Histogram::from_values([0u8, 0, 0, 0, 100, 110, 250, 250]);
        let t = iterative_level(&h).unwrap();
        assert_eq!(t.threshold, 142.5);
        assert_eq!(t.level, 142);
        assert_eq!(t.iterations, 2);
    }

    #[test]
    fn midpoint_fixed_point_is_not_the_lowest() {
        // Three clusters: 0 (x10), 100 (x10), 200 (x10).
        // T0 = 100: lo = {0,100} mean 50, hi = 200 -> T = 125; same partition -> stop at 125.
        // T = 75 would be a fixed point too ((0 + 150)/2 = 75): that is the lowest one,
        // which scikit-image's threshold_isodata returns. The paper's iteration gives 125.
        let mut v = vec![0u8; 10];
        v.extend([100u8; 10]);
        v.extend([200u8; 10]);
        let t = iterative_level(&Histogram::from_values(v)).unwrap();
        assert_eq!(t.threshold, 125.0);
    }

    #[test]
    fn single_level_and_empty() {
        let t = iterative_level(&Histogram::from_values([42u8; 9])).unwrap();
        assert_eq!((t.threshold, t.level, t.iterations), (42.0, 42, 0));
        assert_eq!(
            iterative_level(&Histogram::default()),
            Err(Error::EmptyHistogram)
        );
        assert_eq!(
            otsu_level(&Histogram::default()),
            Err(Error::EmptyHistogram)
        );
        assert_eq!(otsu_level(&Histogram::from_values([9u8; 3])), Ok(9));
    }

    #[test]
    fn two_levels() {
        let t = iterative_level(&Histogram::from_values([3u8, 4])).unwrap();
        assert_eq!(t.threshold, 3.5);
        assert_eq!(otsu_level(&Histogram::from_values([3u8, 4])), Ok(3));
    }

    #[test]
    fn otsu_matches_exhaustive_search() {
        let values: Vec<u8> = (0..500u32)
            .map(|i| ((i * 7919) % 251) as u8 / 3 + (i % 2) as u8 * 120)
            .collect();
        let h = Histogram::from_values(values.iter().copied());
        let n = values.len() as f64;
        let mut best = (-1.0, 0u8);
        for t in 0..255u8 {
            let lo: Vec<f64> = values
                .iter()
                .filter(|&&g| g <= t)
                .map(|&g| f64::from(g))
                .collect();
            let hi: Vec<f64> = values
                .iter()
                .filter(|&&g| g > t)
                .map(|&g| f64::from(g))
                .collect();
            if lo.is_empty() || hi.is_empty() {
                continue;
            }
            let m0 = lo.iter().sum::<f64>() / lo.len() as f64;
            let m1 = hi.iter().sum::<f64>() / hi.len() as f64;
            let var = lo.len() as f64 / n * hi.len() as f64 / n * (m0 - m1).powi(2);
            if var > best.0 * (1.0 + 1e-12) {
                best = (var, t);
            }
        }
        assert_eq!(otsu_level(&h).unwrap(), best.1);
    }

    #[test]
    fn apply_variants_agree() {
        let img = GrayImage::from_fn(7, 5, |x, y| Luma([(x * 37 + y * 11) as u8]));
        let a = threshold(&img, 100);
        let mut b = GrayImage::new(7, 5);
        threshold_into(&img, 100, &mut b).unwrap();
        let mut c = img.clone();
        threshold_mut(&mut c, 100);
        assert_eq!(a, b);
        assert_eq!(a, c);
        for (p, q) in img.pixels().zip(a.pixels()) {
            assert_eq!(q.0[0], if p.0[0] > 100 { 255 } else { 0 });
        }
        let mut wrong = GrayImage::new(5, 7);
        assert!(matches!(
            threshold_into(&img, 1, &mut wrong),
            Err(Error::DimensionMismatch { .. })
        ));
    }
}
