//! GrabCut's image entry point: any size from 1x1 (up to 24x24), any colours
//! (often constant), any box (one pixel, outside, the whole image), depth absent,
//! random, all zero or all 65535.
#![no_main]

use grabcut::image::{ImageBuffer, Luma, Rgb, RgbImage};
use grabcut::{Depth, GrabCutParams, Init, Rect, grabcut};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 8 {
        return;
    }
    let (w, h) = (u32::from(data[0] % 24) + 1, u32::from(data[1] % 24) + 1);
    let rect = Rect::new(
        u32::from(data[2] % 30),
        u32::from(data[3] % 30),
        u32::from(data[4] % 30),
        u32::from(data[5] % 30),
    );
    let mode = data[6];
    let px = &data[8..];
    let get = |i: usize| if px.is_empty() { 0 } else { px[i % px.len()] };
    let constant = mode & 1 == 1;
    let img: RgbImage = ImageBuffer::from_fn(w, h, |x, y| {
        let i = if constant {
            0
        } else {
            3 * (y * w + x) as usize
        };
        Rgb([get(i), get(i + 1), get(i + 2)])
    });
    let depth: ImageBuffer<Luma<u16>, Vec<u16>> = ImageBuffer::from_fn(w, h, |x, y| {
        Luma([match (mode >> 1) & 3 {
            0 => 0,
            1 => u16::MAX,
            _ => u16::from(get((y * w + x) as usize)) * 40,
        }])
    });
    let params = GrabCutParams::default().with_max_iterations(usize::from(mode >> 5) % 4 + 1);
    let d = (mode & 8 != 0).then_some(Depth {
        image: &depth,
        scale: 0.001,
    });
    let _ = grabcut(&img, d, Init::Rect(rect), &params);
    // The bilateral filter too, with a diameter from the input.
    let _ = grabcut::bilateral_filter(&img, i32::from(data[7] % 12) - 2, 25.0, 5.0);
});
