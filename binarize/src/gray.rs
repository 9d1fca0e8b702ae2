//! RGB to grey-scale with ITU-R BT.601 luma weights, bit-exact with OpenCV.
//!
//! OpenCV's `cvtColor(.., COLOR_RGB2GRAY)` on 8-bit images does not compute
//! `0.299 R + 0.587 G + 0.114 B` in floating point: it uses 14-bit fixed-point
//! weights that sum to exactly 2^14 and rounds half up,
//!
//! ```text
//! Y = (4899 R + 9617 G + 1868 B + 8192) >> 14
//! ```
//!
//! We do the same, so our grey image equals OpenCV's pixel for pixel, and a pixel
//! with R = G = B = g maps back to g exactly (the weights sum to 2^14), which a
//! truncated float sum would not guarantee.

use std::ops::Deref;

use image::{GrayImage, ImageBuffer, Luma, Rgb};

use crate::error::{Result, check_size};

/// Fixed-point BT.601 weights for R, G and B, scaled by 2^14 (they sum to 16384).
const WEIGHTS: [u32; 3] = [4899, 9617, 1868];
const SHIFT: u32 = 14;
const HALF: u32 = 1 << (SHIFT - 1);

/// The BT.601 luma of one RGB pixel, rounded as OpenCV rounds it:
/// `(4899 R + 9617 G + 1868 B + 8192) >> 14` (weights scaled by 2^14, summing to
/// exactly 2^14, so R = G = B = g gives g back).
///
/// ```
/// assert_eq!(binarize::luma([255, 255, 255]), 255);
/// assert_eq!(binarize::luma([255, 0, 0]), 76); // 0.299 * 255 = 76.2
/// ```
#[must_use]
#[inline]
pub fn luma(rgb: [u8; 3]) -> u8 {
    let sum = WEIGHTS[0] * u32::from(rgb[0])
        + WEIGHTS[1] * u32::from(rgb[1])
        + WEIGHTS[2] * u32::from(rgb[2])
        + HALF;
    // The weights sum to 2^14, so sum >> 14 <= 255.
    (sum >> SHIFT) as u8
}

/// Converts an RGB image to grey-scale with BT.601 weights, rounded exactly as
/// OpenCV's `cvtColor(.., COLOR_RGB2GRAY)`: `Y = (4899 R + 9617 G + 1868 B + 8192) >> 14`.
///
/// Takes any container (`Vec<u8>`, `&[u8]`, ...), so a camera frame already in
/// memory is read without a copy.
///
/// ```
/// use image::{Rgb, RgbImage};
/// let img = RgbImage::from_pixel(4, 3, Rgb([10, 200, 30]));
/// let grey = binarize::to_gray(&img);
/// assert_eq!(grey.dimensions(), (4, 3));
/// assert_eq!(grey.get_pixel(0, 0).0[0], binarize::luma([10, 200, 30]));
/// ```
#[must_use]
pub fn to_gray<C>(image: &ImageBuffer<Rgb<u8>, C>) -> GrayImage
where
    C: Deref<Target = [u8]>,
{
    let mut out = GrayImage::new(image.width(), image.height());
    convert(image, &mut out);
    out
}

/// Converts into a caller's buffer, reusing its memory.
///
/// # Errors
/// [`Error::DimensionMismatch`](crate::Error::DimensionMismatch) if `out` is not
/// the size of `image`.
pub fn to_gray_into<C, D>(
    image: &ImageBuffer<Rgb<u8>, C>,
    out: &mut ImageBuffer<Luma<u8>, D>,
) -> Result<()>
where
    C: Deref<Target = [u8]>,
    D: std::ops::DerefMut<Target = [u8]>,
{
    check_size(image.dimensions(), out.dimensions())?;
    convert(image, out);
    Ok(())
}

fn convert<C, D>(image: &ImageBuffer<Rgb<u8>, C>, out: &mut ImageBuffer<Luma<u8>, D>)
where
    C: Deref<Target = [u8]>,
    D: std::ops::DerefMut<Target = [u8]>,
{
    let width = image.width() as usize;
    if width == 0 || image.height() == 0 {
        return;
    }
    let n = width * image.height() as usize;
    // `as_raw` may be longer than the image (a container can hold more); use the prefix.
    let src = &image.as_raw()[..3 * n];
    let dst = &mut out.as_mut()[..n];
    let row = |(s, d): (&[u8], &mut [u8])| {
        for (px, g) in s.chunks_exact(3).zip(d.iter_mut()) {
            *g = luma([px[0], px[1], px[2]]);
        }
    };
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        src.par_chunks(3 * width)
            .zip(dst.par_chunks_mut(width))
            .with_min_len(64)
            .for_each(row);
    }
    #[cfg(not(feature = "rayon"))]
    src.chunks(3 * width)
        .zip(dst.chunks_mut(width))
        .for_each(row);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grey_pixels_map_to_themselves() {
        for g in 0..=255u8 {
            assert_eq!(luma([g, g, g]), g);
        }
    }

    #[test]
    fn matches_hand_computed_values() {
        // 0.299*255 = 76.245, 0.587*255 = 149.685, 0.114*255 = 29.07
        assert_eq!(luma([255, 0, 0]), 76);
        assert_eq!(luma([0, 255, 0]), 150);
        assert_eq!(luma([0, 0, 255]), 29);
        // 0.299*100 + 0.587*50 + 0.114*200 = 82.15
        assert_eq!(luma([100, 50, 200]), 82);
    }

    #[test]
    fn into_rejects_wrong_size() {
        let img = image::RgbImage::new(3, 2);
        let mut out = GrayImage::new(2, 3);
        assert!(to_gray_into(&img, &mut out).is_err());
        let mut out = GrayImage::new(3, 2);
        assert!(to_gray_into(&img, &mut out).is_ok());
    }
}
