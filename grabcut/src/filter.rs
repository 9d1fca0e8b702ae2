//! The bilateral filter the paper applies before segmenting, as OpenCV's
//! `bilateralFilter` for 8-bit colour images.
//!
//! OpenCV's choices, reproduced here (see `../shared/peers/vision/check_anchors.py`):
//! the window is a *disk* of radius `d / 2` (or `round(1.5 sigma_space)` when
//! `d <= 0`), not a square; the range kernel uses the **L1** colour distance
//! `|dR| + |dG| + |dB|`, i.e. weight `exp(-L1^2 / (2 sigma_color^2))`; the space
//! kernel `exp(-r^2 / (2 sigma_space^2))`; borders are mirrored without repeating
//! the edge pixel (OpenCV's BORDER_REFLECT_101); the result is rounded half to even.
//!
//! Runs of 16 output pixels are filtered together from planar copies of the
//! image with a mirrored margin, so every tap is one offset for the whole run
//! and the arithmetic vectorises; each pixel's sums are taken in the same order
//! as a direct per-pixel evaluation, which gives the same bytes (tested).

use std::ops::Deref;

use image::{ImageBuffer, Rgb, RgbImage};

use crate::error::{Error, Result};

/// Bilateral filter of an RGB image (OpenCV's `bilateralFilter(src, d,
/// sigma_color, sigma_space)`), parallel over rows with the `rayon` feature (the
/// output does not depend on the thread count).
///
/// ```
/// use image::{Rgb, RgbImage};
/// let img = RgbImage::from_fn(16, 16, |x, _| if x < 8 { Rgb([10, 10, 10]) } else { Rgb([200, 200, 200]) });
/// let out = grabcut::bilateral_filter(&img, 9, 75.0, 75.0)?;
/// // The edge survives: a bilateral filter smooths within regions, not across.
/// assert!(out.get_pixel(6, 8)[0] < 40 && out.get_pixel(9, 8)[0] > 170);
/// # Ok::<(), grabcut::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a non-finite sigma or a window radius above
/// 64.
pub fn bilateral_filter<C>(
    image: &ImageBuffer<Rgb<u8>, C>,
    d: i32,
    sigma_color: f64,
    sigma_space: f64,
) -> Result<RgbImage>
where
    C: Deref<Target = [u8]>,
{
    let Kernel {
        radius,
        color_lut,
        window,
    } = Kernel::new(d, sigma_color, sigma_space)?;
    let (w, h) = image.dimensions();
    let (wi, hi) = (i64::from(w), i64::from(h));
    let mut out = RgbImage::new(w, h);
    if w == 0 || h == 0 {
        return Ok(out);
    }
    let src = &image.as_raw()[..3 * w as usize * h as usize];
    // The image as three planes with a mirrored margin of `radius` pixels: every
    // tap of every pixel is then a fixed offset, and a run of output pixels reads
    // runs of neighbours (so the tap loop vectorises across pixels).
    let r = radius as usize;
    let (pw, ph) = (w as usize + 2 * r, h as usize + 2 * r);
    // Slack past the end: the last run of a row may read (and discard) lanes
    // beyond it.
    let mut planes = vec![vec![0i32; pw * ph + LANES]; 3];
    for py in 0..ph {
        let sy = reflect(py as i64 - radius, hi);
        for px in 0..pw {
            let sx = reflect(px as i64 - radius, wi);
            let s = 3 * (sy * w as usize + sx);
            for (c, plane) in planes.iter_mut().enumerate() {
                plane[py * pw + px] = i32::from(src[s + c]);
            }
        }
    }
    let taps: Vec<(usize, f32)> = window
        .iter()
        .map(|&(dx, dy, ws)| (((dy + radius) as usize) * pw + (dx + radius) as usize, ws))
        .collect();
    let lut = &color_lut;
    let (pr, pg, pb) = (&planes[0], &planes[1], &planes[2]);
    // Lanes of fixed-size arrays read best with indices.
    #[allow(clippy::needless_range_loop)]
    let row = |y: usize, dst: &mut [u8]| {
        // Compiled for AVX2 where the CPU has it: the same bytes (no fused
        // multiply-adds in the lanes' arithmetic).
        crate::simd::with_avx2(
            #[inline(always)]
            || {
                for x0 in (0..w as usize).step_by(LANES) {
                    let n = LANES.min(w as usize - x0);
                    // Index of the run's first pixel in the planes, less the window's
                    // offset of the (-radius, -radius) corner.
                    let corner = y * pw + x0;
                    let centre = corner + r * pw + r;
                    let mut c = [[0i32; LANES]; 3];
                    for (ck, plane) in c.iter_mut().zip([pr, pg, pb]) {
                        ck.copy_from_slice(&plane[centre..centre + LANES]);
                    }
                    let mut acc = [[0.0f32; LANES]; 4];
                    for &(off, ws) in &taps {
                        let at = corner + off;
                        let (qr, qg, qb) = (
                            &pr[at..at + LANES],
                            &pg[at..at + LANES],
                            &pb[at..at + LANES],
                        );
                        for l in 0..LANES {
                            let l1 = (qr[l] - c[0][l]).abs()
                                + (qg[l] - c[1][l]).abs()
                                + (qb[l] - c[2][l]).abs();
                            let wt = ws * lut[(l1 as usize).min(767)];
                            acc[0][l] += wt * qr[l] as f32;
                            acc[1][l] += wt * qg[l] as f32;
                            acc[2][l] += wt * qb[l] as f32;
                            acc[3][l] += wt;
                        }
                    }
                    for l in 0..n {
                        let o = 3 * (x0 + l);
                        for k in 0..3 {
                            dst[o + k] =
                                (acc[k][l] / acc[3][l]).round_ties_even().clamp(0.0, 255.0) as u8;
                        }
                    }
                }
            },
        );
    };
    let stride = 3 * w as usize;
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        out.par_chunks_mut(stride)
            .enumerate()
            .for_each(|(y, d)| row(y, d));
    }
    #[cfg(not(feature = "rayon"))]
    out.chunks_mut(stride)
        .enumerate()
        .for_each(|(y, d)| row(y, d));
    Ok(out)
}

/// Output pixels filtered together.
const LANES: usize = 16;

/// The filter's validated parameters and its two kernels.
struct Kernel {
    radius: i64,
    /// Range weight by L1 colour distance (0..=765).
    color_lut: [f32; 768],
    /// The disk's offsets `(dx, dy)` and their space weights, in tap order.
    window: Vec<(i64, i64, f32)>,
}

impl Kernel {
    fn new(d: i32, sigma_color: f64, sigma_space: f64) -> Result<Self> {
        if !sigma_color.is_finite() {
            return Err(Error::InvalidParameter {
                name: "sigma_color",
                value: sigma_color,
            });
        }
        if !sigma_space.is_finite() {
            return Err(Error::InvalidParameter {
                name: "sigma_space",
                value: sigma_space,
            });
        }
        let sigma_color = if sigma_color <= 0.0 { 1.0 } else { sigma_color };
        let sigma_space = if sigma_space <= 0.0 { 1.0 } else { sigma_space };
        let radius = if d <= 0 {
            (sigma_space * 1.5).round() as i64
        } else {
            i64::from(d / 2)
        }
        .max(1);
        if radius > 64 {
            return Err(Error::InvalidParameter {
                name: "filter radius",
                value: radius as f64,
            });
        }
        let color_lut = std::array::from_fn(|i| {
            (-0.5 * (i * i) as f64 / (sigma_color * sigma_color)).exp() as f32
        });
        let mut window = Vec::new();
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let r2 = (dx * dx + dy * dy) as f64;
                if r2.sqrt() <= radius as f64 {
                    let ws = (-0.5 * r2 / (sigma_space * sigma_space)).exp() as f32;
                    window.push((dx, dy, ws));
                }
            }
        }
        Ok(Self {
            radius,
            color_lut,
            window,
        })
    }
}

/// BORDER_REFLECT_101: -1 -> 1, n -> n - 2 (a 1-pixel axis maps to 0).
fn reflect(v: i64, n: i64) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let m = v.rem_euclid(period);
    (if m >= n { period - m } else { m }) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct per-pixel form of the filter (the implementation before the
    /// planes): the planar one must give the same bytes.
    fn reference(image: &RgbImage, kernel: &Kernel) -> RgbImage {
        let (radius, color_lut, window) = (kernel.radius, &kernel.color_lut, &kernel.window);
        let (w, h) = image.dimensions();
        let (wi, hi) = (i64::from(w), i64::from(h));
        let mut out = RgbImage::new(w, h);
        let src = &image.as_raw()[..3 * w as usize * h as usize];
        let row = |y: usize, dst: &mut [u8]| {
            let y = y as i64;
            for x in 0..wi {
                let c = 3 * (y * wi + x) as usize;
                let (r0, g0, b0) = (
                    i32::from(src[c]),
                    i32::from(src[c + 1]),
                    i32::from(src[c + 2]),
                );
                let (mut sr, mut sg, mut sb, mut sw) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
                let interior = x >= radius && y >= radius && x + radius < wi && y + radius < hi;
                for &(dx, dy, ws) in window {
                    let j = if interior {
                        3 * ((y + dy) * wi + x + dx) as usize
                    } else {
                        3 * (reflect(y + dy, hi) * w as usize + reflect(x + dx, wi))
                    };
                    let (r, g, b) = (
                        i32::from(src[j]),
                        i32::from(src[j + 1]),
                        i32::from(src[j + 2]),
                    );
                    let l1 = ((r - r0).abs() + (g - g0).abs() + (b - b0).abs()) as usize;
                    let wt = ws * color_lut[l1];
                    sr += wt * r as f32;
                    sg += wt * g as f32;
                    sb += wt * b as f32;
                    sw += wt;
                }
                let o = 3 * x as usize;
                dst[o] = (sr / sw).round_ties_even().clamp(0.0, 255.0) as u8;
                dst[o + 1] = (sg / sw).round_ties_even().clamp(0.0, 255.0) as u8;
                dst[o + 2] = (sb / sw).round_ties_even().clamp(0.0, 255.0) as u8;
            }
        };
        let stride = 3 * w as usize;
        out.chunks_mut(stride)
            .enumerate()
            .for_each(|(y, d)| row(y, d));
        out
    }

    #[test]
    fn planar_filter_equals_the_per_pixel_form() {
        let mut state = 0x1234_5678u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for (w, h, d, sc, ss) in [
            (37u32, 23u32, 9, 75.0, 75.0),
            (64, 40, 5, 20.0, 3.0),
            (5, 3, 9, 30.0, 2.0),
            (1, 9, 3, 10.0, 1.0),
            (53, 17, 0, 30.0, 2.0),
        ] {
            let img = RgbImage::from_fn(w, h, |x, y| {
                let n = next();
                let base = if (x / 7 + y / 5) % 2 == 0 { 60 } else { 180 };
                Rgb([
                    (base + (n & 31)) as u8,
                    (base / 2 + ((n >> 8) & 63)) as u8,
                    ((n >> 16) & 255) as u8,
                ])
            });
            let (a, b) = (
                bilateral_filter(&img, d, sc, ss).unwrap(),
                reference(&img, &Kernel::new(d, sc, ss).unwrap()),
            );
            assert_eq!(a, b, "{w}x{h} d={d}");
        }
    }

    #[test]
    fn constant_image_is_unchanged_and_tiny_images_work() {
        let img = RgbImage::from_pixel(5, 3, Rgb([7, 8, 9]));
        assert_eq!(bilateral_filter(&img, 9, 75.0, 75.0).unwrap(), img);
        let one = RgbImage::from_pixel(1, 1, Rgb([1, 2, 3]));
        assert_eq!(bilateral_filter(&one, 5, 10.0, 10.0).unwrap(), one);
        let line = RgbImage::from_fn(1, 7, |_, y| Rgb([y as u8 * 30, 0, 0]));
        assert_eq!(
            bilateral_filter(&line, 3, 1.0, 1.0).unwrap().dimensions(),
            (1, 7)
        );
        assert!(bilateral_filter(&img, 9, f64::NAN, 1.0).is_err());
        assert!(bilateral_filter(&img, 1000, 1.0, 1.0).is_err());
    }

    #[test]
    fn matches_a_direct_evaluation() {
        let img = RgbImage::from_fn(9, 7, |x, y| {
            Rgb([
                (x * 29 + y * 7) as u8,
                (x * y * 5) as u8,
                (200 - x * 11) as u8,
            ])
        });
        let out = bilateral_filter(&img, 5, 30.0, 2.0).unwrap();
        // Pixel (4, 3) is interior for radius 2.
        let (x0, y0) = (4i64, 3i64);
        let p0 = img.get_pixel(4, 3);
        let (mut s, mut sw) = ([0.0f64; 3], 0.0f64);
        for dy in -2i64..=2 {
            for dx in -2i64..=2 {
                if ((dx * dx + dy * dy) as f64).sqrt() > 2.0 {
                    continue;
                }
                let q = img.get_pixel((x0 + dx) as u32, (y0 + dy) as u32);
                let l1: i32 = (0..3)
                    .map(|c| (i32::from(q[c]) - i32::from(p0[c])).abs())
                    .sum();
                let wt = (-((dx * dx + dy * dy) as f64) / 8.0).exp()
                    * (-(f64::from(l1 * l1)) / 1800.0).exp();
                for c in 0..3 {
                    s[c] += wt * f64::from(q[c]);
                }
                sw += wt;
            }
        }
        for (c, sc) in s.iter().enumerate() {
            let expect = (sc / sw).round();
            assert!((f64::from(out.get_pixel(4, 3)[c]) - expect).abs() <= 1.0);
        }
    }
}
