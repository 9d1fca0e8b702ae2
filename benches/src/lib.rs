//! Seeded inputs shared by the benchmarks in `benches/`.
//!
//! Run them with `cargo bench -p boxgrasp-benches`.

use image::{Rgb, RgbImage};

/// A small xorshift64* generator: benchmarks need reproducible inputs, not
/// statistical quality.
#[derive(Debug, Clone)]
pub struct XorShift(u64);

impl XorShift {
    /// A generator from a seed (0 is mapped to a fixed non-zero state).
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self(if seed == 0 {
            0x9E37_79B9_7F4A_7C15
        } else {
            seed
        })
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

/// A synthetic "segmented" colour image: a black background and a noisy,
/// textured elliptical object covering about a quarter of the frame, as the
/// binarisation step sees after GrabCut.
#[must_use]
pub fn segmented_scene(width: u32, height: u32, seed: u64) -> RgbImage {
    let mut rng = XorShift::new(seed);
    let (cx, cy) = (f64::from(width) * 0.55, f64::from(height) * 0.45);
    let (rx, ry) = (f64::from(width) * 0.28, f64::from(height) * 0.3);
    RgbImage::from_fn(width, height, |u, v| {
        let dx = (f64::from(u) - cx) / rx;
        let dy = (f64::from(v) - cy) / ry;
        if dx * dx + dy * dy > 1.0 {
            return Rgb([0, 0, 0]);
        }
        let r = rng.next_u64();
        let n = |shift: u32| ((r >> shift) & 0x3f) as u8;
        let stripe = if (u / 16 + v / 16) % 2 == 0 { 60 } else { 0 };
        Rgb([120 + n(0) + stripe, 90 + n(8), 60 + n(16) + stripe / 2])
    })
}

/// A synthetic photo-like scene for GrabCut: a textured elliptical object on a
/// textured, shaded background, with noise; returns the image and a box around
/// the object (x, y, w, h).
#[must_use]
pub fn grabcut_scene(width: u32, height: u32, seed: u64) -> (RgbImage, (u32, u32, u32, u32)) {
    let mut rng = XorShift::new(seed);
    let (cx, cy) = (f64::from(width) * 0.5, f64::from(height) * 0.52);
    let (rx, ry) = (f64::from(width) * 0.2, f64::from(height) * 0.27);
    let img = RgbImage::from_fn(width, height, |u, v| {
        let (x, y) = (f64::from(u), f64::from(v));
        let n = (rng.next_u64() % 41) as f64 - 20.0;
        let inside = ((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2) <= 1.0;
        let c = if inside {
            let t = ((x * 0.05).sin() + (y * 0.07).cos()) * 25.0;
            [170.0 + t, 90.0 + t * 0.5, 60.0]
        } else {
            let shade = 0.7 + 0.3 * y / f64::from(height);
            let t = ((x * 0.02 + y * 0.03).sin()) * 30.0;
            [(90.0 + t) * shade, (110.0 + t) * shade, (140.0 - t) * shade]
        };
        Rgb(c.map(|c| (c + n).clamp(0.0, 255.0) as u8))
    });
    let bx = (cx - rx * 1.15) as u32;
    let by = (cy - ry * 1.15) as u32;
    (img, (bx, by, (rx * 2.3) as u32, (ry * 2.3) as u32))
}
