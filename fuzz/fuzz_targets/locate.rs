//! The facade's locate: small frames of any content, a camera from the input
//! (validated by the library), depth full of zeros, of the maximum, or random.
#![no_main]

use grasp::grabcut::Rect;
use grasp::image::{ImageBuffer, Luma, Rgb, RgbImage};
use grasp::nalgebra::Isometry3;
use grasp::{Camera, LocateParams, locate};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 12 {
        return;
    }
    let (w, h) = (u32::from(data[0] % 32) + 1, u32::from(data[1] % 32) + 1);
    let rect = Rect::new(
        u32::from(data[2] % 40),
        u32::from(data[3] % 40),
        u32::from(data[4] % 40),
        u32::from(data[5] % 40),
    );
    let f = f64::from(data[6]) * 4.0 - 100.0; // may be negative: the camera must refuse it
    let (cx, cy) = (f64::from(data[7]) / 8.0, f64::from(data[8]) / 8.0);
    let mode = data[9];
    let px = &data[12..];
    let get = |i: usize| if px.is_empty() { 0 } else { px[i % px.len()] };
    let Ok(cam) = Camera::new(w, h, f, f, cx, cy, 0.001, Isometry3::identity()) else {
        return;
    };
    let img: RgbImage = ImageBuffer::from_fn(w, h, |x, y| {
        let i = 3 * (y * w + x) as usize;
        Rgb([get(i), get(i + 1), get(i + 2)])
    });
    let dw = if mode & 16 != 0 { w + 1 } else { w }; // sometimes the wrong size
    let depth: ImageBuffer<Luma<u16>, Vec<u16>> = ImageBuffer::from_fn(dw, h, |x, y| {
        Luma([match mode & 3 {
            0 => 0,
            1 => u16::MAX,
            _ => 300 + u16::from(get((y * w + x) as usize)) * 4,
        }])
    });
    let mut p = LocateParams::default();
    p.grabcut = p.grabcut.with_max_iterations(2);
    p.depth_in_segmentation = mode & 4 != 0;
    if let Ok(found) = locate(&img, &depth, &cam, rect, &p) {
        assert!(
            found.base_xyz.iter().all(|v| v.is_finite()),
            "a non-finite grasp point"
        );
    }
});
