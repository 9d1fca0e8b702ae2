//! The paper's Fig. 11 panels for one located target: the filtered image with
//! the operator's box, the segmented image, the binary image, and the centroid
//! with the grasp point, in a 2x2 grid at half size.

use grasp::Located;
use grasp::grabcut::Rect;
use grasp::image::{Rgb, RgbImage, imageops};

use crate::plot::{line, text};

fn rect_outline(img: &mut RgbImage, r: Rect, c: [u8; 3]) {
    let (x0, y0) = (f64::from(r.x), f64::from(r.y));
    let (x1, y1) = (
        f64::from(r.x + r.width.max(1) - 1),
        f64::from(r.y + r.height.max(1) - 1),
    );
    for (a, b) in [
        ((x0, y0), (x1, y0)),
        ((x1, y0), (x1, y1)),
        ((x1, y1), (x0, y1)),
        ((x0, y1), (x0, y0)),
    ] {
        line(img, a, b, c, 3);
    }
}

fn dot(img: &mut RgbImage, (u, v): (f64, f64), r: f64, c: [u8; 3]) {
    let ri = r.ceil() as i64;
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            let (x, y) = (u.round() as i64 + dx, v.round() as i64 + dy);
            if (dx * dx + dy * dy) as f64 <= r * r
                && x >= 0
                && y >= 0
                && (x as u32) < img.width()
                && (y as u32) < img.height()
            {
                img.put_pixel(x as u32, y as u32, Rgb(c));
            }
        }
    }
}

/// The four panels; `grasp_px` is E projected into the image (if in front of the camera).
pub(crate) fn fig11(
    color: &RgbImage,
    found: &Located,
    rect: Rect,
    grasp_px: Option<(f64, f64)>,
) -> RgbImage {
    let (w, h) = color.dimensions();
    let mut a = found.filtered.clone();
    rect_outline(&mut a, rect, [255, 230, 0]);
    let b = RgbImage::from_fn(w, h, |x, y| {
        if found.segmentation.get_pixel(x, y).0[0] > 0 {
            *found.filtered.get_pixel(x, y)
        } else {
            Rgb([0, 0, 0])
        }
    });
    let c = RgbImage::from_fn(w, h, |x, y| {
        let m = found.mask.get_pixel(x, y).0[0];
        Rgb([m, m, m])
    });
    let mut d = color.clone();
    dot(&mut d, (found.pixel.x, found.pixel.y), 6.0, [255, 0, 0]);
    if let Some(p) = grasp_px {
        dot(&mut d, p, 6.0, [0, 255, 255]);
    }
    let (hw, hh) = ((w / 2).max(1), (h / 2).max(1));
    let mut out = RgbImage::from_pixel(2 * hw, 2 * hh + 28, Rgb([255, 255, 255]));
    let titles = [
        "(A) FILTERED + BOX",
        "(B) SEGMENTED",
        "(C) BINARY",
        "(D) CENTROID (RED), GRASP POINT (CYAN)",
    ];
    for (k, (img, title)) in [a, b, c, d].iter().zip(titles).enumerate() {
        let small = imageops::resize(img, hw, hh, imageops::FilterType::Triangle);
        let (ox, oy) = ((k as u32 % 2) * hw, (k as u32 / 2) * (hh + 14));
        imageops::replace(&mut out, &small, i64::from(ox), i64::from(oy) + 14);
        text(
            &mut out,
            i64::from(ox) + 4,
            i64::from(oy) + 2,
            title,
            [0, 0, 0],
        );
    }
    out
}
