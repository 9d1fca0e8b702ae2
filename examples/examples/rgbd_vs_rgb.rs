//! RGB versus RGB-D GrabCut on rendered table-top scenes where the target is
//! coloured like the table (the paper's future work): prints one row per scene
//! with the mislabelled pixels of each mode.
//!
//! ```text
//! cargo run --release -p boxgrasp-examples --example rgbd_vs_rgb
//! ```
//!
//! A pinhole camera (f = 500 px, 320x240) looks down at a table 0.8-1.0 m away,
//! tilted towards it; a box-shaped target stands on the table. Table and target
//! share one colour texture; depth has 1 mm noise (scaled with distance) and 3 %
//! holes. The operator's box is the target's projected extent grown by 15 %.

use grasp::grabcut::image::{ImageBuffer, Luma, Rgb, RgbImage};
use grasp::grabcut::{Depth, GrabCutParams, Init, Rect, grabcut};

struct Scene {
    rgb: RgbImage,
    depth: ImageBuffer<Luma<u16>, Vec<u16>>,
    truth: Vec<bool>,
    rect: Rect,
}

fn hash(mut x: u64) -> f64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Renders one scene: camera at the origin looking along +z (y down); table plane
/// through (0, 0.15, 0.9) tilted by `tilt`; target box of half-size `half` and
/// height `height` centred at table coordinates `(cx, cz)`.
fn render(seed: u64, tilt: f64, cx: f64, cz: f64, half: f64, height: f64) -> Scene {
    let (w, h, f) = (320u32, 240u32, 500.0);
    // Table: y = y0 + (z - 0.9) * tan(tilt) ... normal n = (0, -cos, sin) up-ish.
    let (s, c) = tilt.sin_cos();
    let n = [0.0, -c, -s]; // "up" off the table: towards -y and the camera
    let p0 = [0.0, 0.15, 0.9];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    // Table frame: e1 = x, e2 = along the table away from the camera.
    let e1 = [1.0, 0.0, 0.0];
    let e2 = [0.0, -s, c];
    let centre = [
        p0[0] + cx * e1[0] + cz * e2[0],
        p0[1] + cx * e1[1] + cz * e2[1],
        p0[2] + cx * e1[2] + cz * e2[2],
    ];
    let texture = |a: f64, b: f64| {
        // Wood-like stripes plus grain, the same for table and target.
        let t = (a * 40.0 + (b * 7.0).sin() * 2.0).sin() * 0.5 + 0.5;
        let g =
            hash(((a * 900.0) as i64 as u64).wrapping_mul(31) ^ ((b * 900.0) as i64 as u64) ^ seed);
        [
            150.0 + 50.0 * t + 20.0 * g,
            110.0 + 35.0 * t + 15.0 * g,
            70.0 + 20.0 * t + 10.0 * g,
        ]
    };
    let mut rgb = RgbImage::new(w, h);
    let mut depth = ImageBuffer::new(w, h);
    let mut truth = vec![false; (w * h) as usize];
    let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for v in 0..h {
        for u in 0..w {
            let ray = [(f64::from(u) - 159.5) / f, (f64::from(v) - 119.5) / f, 1.0];
            // Table hit.
            let t_table = dot(n, p0) / dot(n, ray);
            let mut best = (f64::INFINITY, [40.0, 40.0, 45.0], false);
            if t_table > 0.0 {
                let p = [ray[0] * t_table, ray[1] * t_table, ray[2] * t_table];
                let d = [p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]];
                best = (t_table, texture(dot(d, e1), dot(d, e2)), false);
            }
            // Target: slab test in the table frame (e1, e2, n) around its centre.
            let o = [-centre[0], -centre[1], -centre[2]];
            let axes = [(e1, half), (e2, half), (n, height / 2.0)];
            let lift = height / 2.0;
            let (mut tmin, mut tmax) = (0.0f64, f64::INFINITY);
            for (k, (ax, ext)) in axes.iter().enumerate() {
                let off = if k == 2 { lift } else { 0.0 };
                let (oa, ra) = (dot(o, *ax) - off, dot(ray, *ax));
                let (ta, tb) = ((-ext - oa) / ra, (ext - oa) / ra);
                tmin = tmin.max(ta.min(tb));
                tmax = tmax.min(ta.max(tb));
            }
            if tmin <= tmax && tmin > 0.0 && tmin < best.0 {
                let p = [
                    ray[0] * tmin - centre[0],
                    ray[1] * tmin - centre[1],
                    ray[2] * tmin - centre[2],
                ];
                let top = (dot(p, n) - height).abs() < 1e-6;
                let shade = if top { 1.0 } else { 0.93 };
                let col = texture(dot(p, e1) + 0.37, dot(p, e2) + dot(p, n)).map(|x| x * shade);
                best = (tmin, col, true);
                let (fu, fv) = (f64::from(u), f64::from(v));
                u0 = u0.min(fu);
                v0 = v0.min(fv);
                u1 = u1.max(fu);
                v1 = v1.max(fv);
            }
            let i = (v * w + u) as usize;
            truth[i] = best.2;
            let noise = (hash(seed ^ (i as u64) << 1) - 0.5) * 16.0;
            rgb.put_pixel(
                u,
                v,
                Rgb(best.1.map(|x| (x + noise).clamp(0.0, 255.0) as u8)),
            );
            let z = best.0 * ray[2];
            let hole = hash(seed.wrapping_mul(7) ^ i as u64) < 0.03;
            let dz = (hash(seed.wrapping_mul(13) ^ i as u64) - 0.5) * 0.002 * z * z;
            let raw = if hole || !z.is_finite() {
                0
            } else {
                ((z + dz) * 1000.0).round().clamp(0.0, 65535.0) as u16
            };
            depth.put_pixel(u, v, Luma([raw]));
        }
    }
    let (gw, gh) = ((u1 - u0) * 0.15, (v1 - v0) * 0.15);
    let rect = Rect::new(
        (u0 - gw).max(0.0) as u32,
        (v0 - gh).max(0.0) as u32,
        (u1 - u0 + 2.0 * gw) as u32 + 1,
        (v1 - v0 + 2.0 * gh) as u32 + 1,
    );
    Scene {
        rgb,
        depth,
        truth,
        rect,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenes = [
        (1, 0.6, 0.0, 0.0, 0.05, 0.08),
        (2, 0.8, -0.06, 0.05, 0.04, 0.12),
        (3, 0.5, 0.08, -0.04, 0.06, 0.05),
        (4, 0.9, 0.02, 0.1, 0.035, 0.15),
        (5, 0.7, -0.1, -0.08, 0.05, 0.06),
        (6, 0.65, 0.05, 0.02, 0.03, 0.04),
    ];
    println!("| scene | target px | box px | RGB errors | RGB-D errors |");
    println!("|---|---:|---:|---:|---:|");
    let (mut total_rgb, mut total_rgbd) = (0usize, 0usize);
    for (seed, tilt, cx, cz, half, height) in scenes {
        let s = render(seed, tilt, cx, cz, half, height);
        let p = GrabCutParams::default();
        let errors = |mask: &grasp::grabcut::image::GrayImage| {
            mask.pixels()
                .zip(&s.truth)
                .filter(|(m, t)| (m.0[0] > 0) != **t)
                .count()
        };
        let rgb = grabcut::<Vec<u8>, Vec<u16>>(&s.rgb, None, Init::Rect(s.rect), &p)?;
        let rgbd = grabcut(
            &s.rgb,
            Some(Depth {
                image: &s.depth,
                scale: 0.001,
            }),
            Init::Rect(s.rect),
            &p,
        )?;
        let (a, b) = (errors(&rgb.mask()), errors(&rgbd.mask()));
        total_rgb += a;
        total_rgbd += b;
        println!(
            "| {seed} (tilt {tilt}, {:.0}x{:.0} cm, {:.0} cm tall) | {} | {} | {a} | {b} |",
            2.0 * half * 100.0,
            2.0 * half * 100.0,
            height * 100.0,
            s.truth.iter().filter(|&&t| t).count(),
            s.rect.width * s.rect.height,
        );
        if std::env::args().any(|a| a == "--save") {
            s.rgb.save(format!("rgbd_scene_{seed}.png"))?;
            rgbd.mask().save(format!("rgbd_scene_{seed}_rgbd.png"))?;
            rgb.mask().save(format!("rgbd_scene_{seed}_rgb.png"))?;
        }
    }
    println!("| total | | | {total_rgb} | {total_rgbd} |");
    Ok(())
}
