//! Renders `examples/data/segmented.png`, the image the README's first command
//! thresholds: a table-top object as GrabCut leaves it (background set to black),
//! with shading, texture and a few stray specks.
//!
//! ```text
//! cargo run --release -p boxgrasp-examples --example render_segmented [OUT.png]
//! ```

use grasp::binarize::image::{Rgb, RgbImage};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/data/segmented.png".to_owned());
    let (w, h) = (320u32, 240u32);
    let mut state = 0x1234_5678_9abc_def1u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f64 / f64::from(1u32 << 24) - 0.5
    };
    let img = RgbImage::from_fn(w, h, |u, v| {
        let (x, y) = (f64::from(u), f64::from(v));
        // A box-shaped carton, seen slightly from above: top face and front face.
        let front = (120.0..=210.0).contains(&x) && (110.0..=190.0).contains(&y);
        let top = (80.0..110.0).contains(&y)
            && x >= 120.0 + (110.0 - y) * 0.6
            && x <= 210.0 + (110.0 - y) * 0.6;
        let speck = (u % 97 == 13 && v % 71 == 9) || (u == 30 && v < 4);
        let n = noise() * 24.0;
        let c = if top {
            [205.0 + n, 170.0 + n, 90.0 + n]
        } else if front {
            // Darker towards the bottom, with a printed stripe.
            let shade = 1.0 - (y - 110.0) / 260.0;
            let stripe = if (140.0..150.0).contains(&y) {
                0.55
            } else {
                1.0
            };
            [
                185.0 * shade * stripe + n,
                140.0 * shade * stripe + n,
                60.0 * shade + n,
            ]
        } else if speck {
            [150.0, 150.0, 150.0]
        } else {
            [0.0, 0.0, 0.0]
        };
        Rgb(c.map(|x: f64| x.clamp(0.0, 255.0) as u8))
    });
    img.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
