//! Image moments of a mask: raw, central, normalised, Hu's seven invariants,
//! the centroid and the equivalent ellipse.
//!
//! Conventions are OpenCV's `cv::moments`: pixel `(u, v)` = (column, row) has
//! its centre at integer coordinates, `(0, 0)` being the top-left pixel's centre,
//! u to the right and v down, and
//!
//! ```text
//! M_pq = sum over object pixels of u^p v^q           (binary: every pixel weighs 1)
//! centroid = (M10 / M00, M01 / M00)                  (the paper's Eq. 12)
//! mu_pq = sum (u - ū)^p (v - v̄)^q,   nu_pq = mu_pq / M00^(1 + (p + q)/2)
//! ```
//!
//! The paper's Eq. 13 measures y upwards from the lower-left corner; use
//! [`to_lower_left`] for that, the library itself never does.

use std::ops::Deref;

use image::{ImageBuffer, Luma};
use nalgebra::Point2;

/// Raw moments up to order 3, with everything derived from them.
///
/// ```
/// use image::GrayImage;
/// use binarize::Moments;
/// // A 3x2 block whose top-left pixel is (2, 1).
/// let mask = GrayImage::from_fn(8, 8, |u, v| image::Luma([if (2..5).contains(&u) && (1..3).contains(&v) { 255 } else { 0 }]));
/// let m = Moments::from_mask(&mask);
/// assert_eq!(m.m00, 6.0);
/// let c = m.centroid().unwrap();
/// assert_eq!((c.x, c.y), (3.0, 1.5));
/// assert!(Moments::from_mask(&image::GrayImage::new(4, 4)).centroid().is_none());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moments {
    /// M00: the area (pixel count for a mask).
    pub m00: f64,
    /// M10.
    pub m10: f64,
    /// M01.
    pub m01: f64,
    /// M20.
    pub m20: f64,
    /// M11.
    pub m11: f64,
    /// M02.
    pub m02: f64,
    /// M30.
    pub m30: f64,
    /// M21.
    pub m21: f64,
    /// M12.
    pub m12: f64,
    /// M03.
    pub m03: f64,
}

/// Central moments mu_pq, order 2 and 3 (mu00 = M00, mu10 = mu01 = 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)] // field names are the moments' names
pub struct CentralMoments {
    pub mu20: f64,
    pub mu11: f64,
    pub mu02: f64,
    pub mu30: f64,
    pub mu21: f64,
    pub mu12: f64,
    pub mu03: f64,
}

/// Normalised central moments nu_pq = mu_pq / M00^(1 + (p+q)/2): invariant to
/// translation and scale.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[allow(missing_docs)]
pub struct NormalizedMoments {
    pub nu20: f64,
    pub nu11: f64,
    pub nu02: f64,
    pub nu30: f64,
    pub nu21: f64,
    pub nu12: f64,
    pub nu03: f64,
}

/// The ellipse with the same second moments as the shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre (the centroid), image coordinates.
    pub center: Point2<f64>,
    /// Semi-axis along [`Ellipse::angle`], in pixels: `2 sqrt(lambda_max)`.
    pub semi_major: f64,
    /// Semi-axis across it: `2 sqrt(lambda_min)`.
    pub semi_minor: f64,
    /// Angle of the major axis from the +u axis towards +v (clockwise on screen,
    /// since v points down), radians in `(-pi/2, pi/2]`.
    pub angle: f64,
}

/// Per-row power sums: sum w, sum w u, sum w u^2, sum w u^3.
#[derive(Clone, Copy, Default)]
struct RowSums {
    s0: f64,
    s1: f64,
    s2: f64,
    s3: f64,
}

/// `(sum u^0, sum u^1, sum u^2, sum u^3)` over `u in 0..n`, in closed form
/// (Faulhaber): n, n(n-1)/2, (n-1)n(2n-1)/6, (n(n-1)/2)^2. Exact in u128 for any
/// `n < 2^32`.
fn power_prefix(n: u64) -> [u128; 4] {
    let n = u128::from(n);
    let s1 = n * n.saturating_sub(1) / 2;
    let s2 = n.saturating_sub(1) * n * (2 * n).saturating_sub(1) / 6;
    [n, s1, s2, s1 * s1]
}

/// Row sums of a binary predicate, by runs: each run `a..b` of selected pixels
/// adds `prefix(b) - prefix(a)`, so the per-pixel work is only the test, and the
/// sums are exact whatever the width.
fn binary_row_sums(row: &[u8], selected: impl Fn(u8) -> bool) -> RowSums {
    let mut acc = [0u128; 4];
    let mut u = 0usize;
    while u < row.len() {
        let Some(a) = row[u..].iter().position(|&g| selected(g)) else {
            break;
        };
        let a = u + a;
        let b = row[a..]
            .iter()
            .position(|&g| !selected(g))
            .map_or(row.len(), |len| a + len);
        let (pa, pb) = (power_prefix(a as u64), power_prefix(b as u64));
        for k in 0..4 {
            acc[k] += pb[k] - pa[k];
        }
        u = b;
    }
    RowSums {
        s0: acc[0] as f64,
        s1: acc[1] as f64,
        s2: acc[2] as f64,
        s3: acc[3] as f64,
    }
}

/// Widest row whose intensity-weighted sums are exact in u64:
/// sum w u^3 < 255 * W^4 / 4 < 2^64.
const EXACT_ROW_WIDTH: usize = 8192;

/// Row sums with each pixel weighted by its grey value.
fn weighted_row_sums(row: &[u8]) -> RowSums {
    if row.len() <= EXACT_ROW_WIDTH {
        let (mut s0, mut s1, mut s2, mut s3) = (0u64, 0u64, 0u64, 0u64);
        for (u, &g) in (0u64..).zip(row) {
            let w = u64::from(g);
            s0 += w;
            s1 += w * u;
            s2 += w * u * u;
            s3 += w * u * u * u;
        }
        RowSums {
            s0: s0 as f64,
            s1: s1 as f64,
            s2: s2 as f64,
            s3: s3 as f64,
        }
    } else {
        let mut s = RowSums::default();
        for (u, &g) in (0u64..).zip(row) {
            let (w, u) = (f64::from(g), u as f64);
            s.s0 += w;
            s.s1 += w * u;
            s.s2 += w * u * u;
            s.s3 += w * u * u * u;
        }
        s
    }
}

impl Moments {
    /// Moments of a binary mask: every non-zero pixel weighs 1 (OpenCV's
    /// `moments(mask, binaryImage = true)`).
    #[must_use]
    pub fn from_mask<C>(mask: &ImageBuffer<Luma<u8>, C>) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        Self::accumulate(mask, |row| binary_row_sums(row, |g| g != 0))
    }

    /// Moments of a grey image with each pixel weighted by its value (OpenCV's
    /// `moments(img)`).
    #[must_use]
    pub fn from_gray<C>(image: &ImageBuffer<Luma<u8>, C>) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        Self::accumulate(image, weighted_row_sums)
    }

    /// Moments of the pixels strictly above `level`, computed straight from the
    /// grey image without writing a mask: equal to
    /// `from_mask(&threshold(image, level))`.
    #[must_use]
    pub fn from_gray_above<C>(image: &ImageBuffer<Luma<u8>, C>, level: u8) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        Self::accumulate(image, |row| binary_row_sums(row, |g| g > level))
    }

    fn accumulate<C>(
        image: &ImageBuffer<Luma<u8>, C>,
        row_sums: impl Fn(&[u8]) -> RowSums + Sync + Send,
    ) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        let width = image.width() as usize;
        let height = image.height() as usize;
        if width == 0 || height == 0 {
            return Self::default();
        }
        let raw = &image.as_raw()[..width * height];
        // Each row's power sums are exact integers; rows are then combined with
        // their v powers in f64 (as OpenCV combines its tiles).
        let fold_row = |mut m: Self, (v, s): (usize, RowSums)| {
            let v = v as f64;
            let (s0, s1, s2, s3) = (s.s0, s.s1, s.s2, s.s3);
            m.m00 += s0;
            m.m10 += s1;
            m.m01 += s0 * v;
            m.m20 += s2;
            m.m11 += s1 * v;
            m.m02 += s0 * v * v;
            m.m30 += s3;
            m.m21 += s2 * v;
            m.m12 += s1 * v * v;
            m.m03 += s0 * v * v * v;
            m
        };
        // Row sums may be computed in parallel; they are always added in row order,
        // so the result does not depend on the thread count.
        #[cfg(feature = "rayon")]
        let sums: Vec<RowSums> = {
            use rayon::prelude::*;
            raw.par_chunks(width)
                .with_min_len(64)
                .map(row_sums)
                .collect()
        };
        #[cfg(not(feature = "rayon"))]
        let sums: Vec<RowSums> = raw.chunks(width).map(row_sums).collect();
        sums.into_iter().enumerate().fold(Self::default(), fold_row)
    }

    /// The centroid `(M10/M00, M01/M00)` in image coordinates; `None` for an
    /// empty mask.
    #[must_use]
    pub fn centroid(&self) -> Option<Point2<f64>> {
        (self.m00 > 0.0).then(|| Point2::new(self.m10 / self.m00, self.m01 / self.m00))
    }

    /// Central moments (all zero for an empty mask).
    #[must_use]
    pub fn central(&self) -> CentralMoments {
        let Some(c) = self.centroid() else {
            return CentralMoments::default();
        };
        let (x, y) = (c.x, c.y);
        CentralMoments {
            mu20: self.m20 - x * self.m10,
            mu11: self.m11 - x * self.m01,
            mu02: self.m02 - y * self.m01,
            mu30: self.m30 - x * (3.0 * self.m20 - 2.0 * x * self.m10),
            mu21: self.m21 - x * (2.0 * self.m11 - 2.0 * y * self.m10) - y * self.m20,
            mu12: self.m12 - y * (2.0 * self.m11 - 2.0 * x * self.m01) - x * self.m02,
            mu03: self.m03 - y * (3.0 * self.m02 - 2.0 * y * self.m01),
        }
    }

    /// Normalised central moments (all zero for an empty mask).
    #[must_use]
    pub fn normalized(&self) -> NormalizedMoments {
        if self.m00 <= 0.0 {
            return NormalizedMoments::default();
        }
        let mu = self.central();
        let s2 = self.m00 * self.m00; // M00^(1 + 2/2)
        let s3 = s2 * self.m00.sqrt(); // M00^(1 + 3/2)
        NormalizedMoments {
            nu20: mu.mu20 / s2,
            nu11: mu.mu11 / s2,
            nu02: mu.mu02 / s2,
            nu30: mu.mu30 / s3,
            nu21: mu.mu21 / s3,
            nu12: mu.mu12 / s3,
            nu03: mu.mu03 / s3,
        }
    }

    /// Hu's seven moment invariants (Hu 1962), from the normalised moments;
    /// invariant to translation, scale and rotation (the seventh changes sign
    /// under reflection).
    #[must_use]
    pub fn hu(&self) -> [f64; 7] {
        let n = self.normalized();
        let (n20, n11, n02) = (n.nu20, n.nu11, n.nu02);
        let (n30, n21, n12, n03) = (n.nu30, n.nu21, n.nu12, n.nu03);
        let a = n30 + n12;
        let b = n21 + n03;
        let c = n30 - 3.0 * n12;
        let d = 3.0 * n21 - n03;
        [
            n20 + n02,
            (n20 - n02).powi(2) + 4.0 * n11 * n11,
            c * c + d * d,
            a * a + b * b,
            c * a * (a * a - 3.0 * b * b) + d * b * (3.0 * a * a - b * b),
            (n20 - n02) * (a * a - b * b) + 4.0 * n11 * a * b,
            d * a * (a * a - 3.0 * b * b) - c * b * (3.0 * a * a - b * b),
        ]
    }

    /// The principal-axis angle `0.5 atan2(2 mu11, mu20 - mu02)`, radians from +u
    /// towards +v; `None` for an empty mask. A shape with no preferred direction
    /// (a disc, a square) gives 0.
    #[must_use]
    pub fn orientation(&self) -> Option<f64> {
        self.centroid()?;
        let mu = self.central();
        Some(0.5 * (2.0 * mu.mu11).atan2(mu.mu20 - mu.mu02))
    }

    /// The equivalent ellipse: same area centre and second moments; `None` for an
    /// empty mask. Its semi-axes are `2 sqrt(lambda)` for the eigenvalues `lambda`
    /// of the covariance `[[mu20, mu11], [mu11, mu02]] / M00`.
    #[must_use]
    pub fn ellipse(&self) -> Option<Ellipse> {
        let center = self.centroid()?;
        let mu = self.central();
        let (a, b, c) = (mu.mu20 / self.m00, mu.mu11 / self.m00, mu.mu02 / self.m00);
        let mean = 0.5 * (a + c);
        let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let angle = 0.5 * (2.0 * b).atan2(a - c);
        Some(Ellipse {
            center,
            semi_major: 2.0 * (mean + radius).max(0.0).sqrt(),
            semi_minor: 2.0 * (mean - radius).max(0.0).sqrt(),
            angle,
        })
    }
}

/// Converts image coordinates (origin at the top-left pixel's centre, v down) to
/// the paper's Eq. 13 frame: origin at the lower-left pixel's centre, y up,
/// `(x, y) = (u, height - 1 - v)`.
///
/// ```
/// let p = binarize::to_lower_left(nalgebra::Point2::new(3.0, 0.0), 10);
/// assert_eq!((p.x, p.y), (3.0, 9.0));
/// ```
#[must_use]
pub fn to_lower_left(p: Point2<f64>, height: u32) -> Point2<f64> {
    Point2::new(p.x, f64::from(height) - 1.0 - p.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::GrayImage;

    #[test]
    fn single_pixel() {
        let mut m = GrayImage::new(5, 4);
        m.put_pixel(3, 2, Luma([255]));
        let mo = Moments::from_mask(&m);
        assert_eq!(mo.m00, 1.0);
        assert_eq!(
            (mo.m10, mo.m01, mo.m20, mo.m11, mo.m02),
            (3.0, 2.0, 9.0, 6.0, 4.0)
        );
        assert_eq!((mo.m30, mo.m21, mo.m12, mo.m03), (27.0, 18.0, 12.0, 8.0));
        let mu = mo.central();
        assert_eq!((mu.mu20, mu.mu11, mu.mu02), (0.0, 0.0, 0.0));
    }

    #[test]
    fn horizontal_bar_ellipse() {
        // A 9x1 bar: variance along u = (81 - 1)/12 = 20/3, none along v.
        let m = GrayImage::from_fn(12, 3, |u, v| {
            Luma([if v == 1 && (1..10).contains(&u) { 1 } else { 0 }])
        });
        let mo = Moments::from_mask(&m);
        let e = mo.ellipse().unwrap();
        assert_eq!(e.angle, 0.0);
        assert!((e.semi_major - 2.0 * (20.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(e.semi_minor, 0.0);
        assert_eq!(e.center, Point2::new(5.0, 1.0));
    }

    #[test]
    fn diagonal_orientation() {
        let m = GrayImage::from_fn(10, 10, |u, v| Luma([u8::from(u == v) * 255]));
        let a = Moments::from_mask(&m).orientation().unwrap();
        assert!((a - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn weighted_and_threshold_forms() {
        let g = GrayImage::from_fn(6, 5, |u, v| Luma([(u * 40 + v * 3) as u8]));
        let w = Moments::from_gray(&g);
        let direct: f64 = g.pixels().map(|p| f64::from(p.0[0])).sum();
        assert_eq!(w.m00, direct);
        let above = Moments::from_gray_above(&g, 100);
        let mask = crate::threshold(&g, 100);
        assert_eq!(above, Moments::from_mask(&mask));
    }

    #[test]
    fn run_sums_match_per_pixel_sums() {
        let row: Vec<u8> = (0..300u32)
            .map(|i| if (i * 7919) % 13 < 6 { 255 } else { 0 })
            .collect();
        let s = binary_row_sums(&row, |g| g != 0);
        let mut e = [0u64; 4];
        for (u, &g) in (0u64..).zip(&row) {
            if g != 0 {
                e[0] += 1;
                e[1] += u;
                e[2] += u * u;
                e[3] += u * u * u;
            }
        }
        assert_eq!([s.s0, s.s1, s.s2, s.s3], e.map(|x| x as f64));
        let all = binary_row_sums(&[1; 5], |g| g != 0);
        assert_eq!([all.s0, all.s1, all.s2, all.s3], [5.0, 10.0, 30.0, 100.0]);
    }

    #[test]
    fn empty_is_none_not_nan() {
        let mo = Moments::from_mask(&GrayImage::new(0, 0));
        assert!(mo.centroid().is_none());
        assert!(mo.orientation().is_none());
        assert!(mo.ellipse().is_none());
        assert!(mo.hu().iter().all(|h| *h == 0.0));
    }
}
