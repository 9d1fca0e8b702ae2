//! The paper's Table I on the project's own rendered scenes: per-axis deviation
//! of the located grasp point from the target's true volumetric centroid, for
//! our 3-D estimate and for the paper's plain method (the depth at the mask
//! centroid's pixel), over `varied_scene(0..N)`.
//!
//! ```text
//! cargo run --release -p boxgrasp --example locate_eval -- [N]
//! ```

use grasp::render::varied_scene;
use grasp::{LocateParams, locate};

fn main() {
    if let Ok(list) = std::env::var("DUMP") {
        for i in list.split(',').filter_map(|s| s.parse().ok()) {
            dump(i, "/tmp");
        }
        return;
    }
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let mut ours = Vec::new();
    let mut plain = Vec::new();
    let mut times = Vec::new();
    println!("| scene | shape | notes | ours dx dy dz (mm) | plain dx dy dz (mm) |");
    println!("|---|---|---|---|---|");
    for i in 0..n {
        let mut spec = varied_scene(i);
        spec.depth_noise = std::env::var("NOISE").map_or(true, |v| v != "0");
        let r = spec.render().unwrap();
        let Some(rect) = r.operator_box(0.15) else {
            println!("| {i} | - | target not visible | - | - |");
            continue;
        };
        let t = std::time::Instant::now();
        let found = match locate(
            &r.color,
            &r.depth,
            &spec.camera,
            rect,
            &LocateParams::default(),
        ) {
            Ok(f) => f,
            Err(e) => {
                println!("| {i} | - | error: {e} | - | - |");
                continue;
            }
        };
        times.push(t.elapsed().as_secs_f64());
        let truth = r.target_centroid.expect("the scene has its target");
        let e = found.base_xyz - truth;
        let p = found.plain_base_xyz.map(|p| p - truth);
        let shape = ["cylinder", "box", "ball"][(i % 3) as usize];
        let notes = match (i % 4 == 3, i % 5 == 4) {
            (true, true) => "table-coloured, occluded",
            (true, false) => "table-coloured",
            (false, true) => "occluded",
            _ => "",
        };
        let mm = |v: nalgebra::Vector3<f64>| {
            format!("{:+.1} {:+.1} {:+.1}", v.x * 1e3, v.y * 1e3, v.z * 1e3)
        };
        println!(
            "| {i} | {shape} | {notes} | {} | {} |",
            mm(e),
            p.map_or("-".into(), mm)
        );
        ours.push(e);
        if let Some(p) = p {
            plain.push(p);
        }
    }
    let summary = |name: &str, v: &[nalgebra::Vector3<f64>]| {
        if v.is_empty() {
            return;
        }
        let max_axis = (0..3)
            .map(|a| v.iter().map(|e| e[a].abs()).fold(0.0, f64::max) * 1e3)
            .collect::<Vec<_>>();
        let mut n3: Vec<f64> = v.iter().map(|e| e.norm() * 1e3).collect();
        n3.sort_by(f64::total_cmp);
        let p = |q: f64| n3[((n3.len() - 1) as f64 * q).round() as usize];
        let within = v
            .iter()
            .filter(|e| e.iter().all(|c| c.abs() < 0.008))
            .count();
        println!(
            "{name}: {} scenes, max |dx| {:.1} |dy| {:.1} |dz| {:.1} mm; 3-D error median {:.1}, p95 {:.1}, max {:.1} mm; all axes < 8 mm in {within}",
            v.len(),
            max_axis[0],
            max_axis[1],
            max_axis[2],
            p(0.5),
            p(0.95),
            p(1.0)
        );
    };
    summary("ours ", &ours);
    summary("plain", &plain);
    times.sort_by(f64::total_cmp);
    if !times.is_empty() {
        println!(
            "locate wall time: median {:.1} ms",
            times[times.len() / 2] * 1e3
        );
    }
}

/// Writes colour | GrabCut mask | final mask side by side for scene `i` into `dir`.
fn dump(i: u64, dir: &str) {
    let spec = varied_scene(i);
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.15).expect("the target is visible");
    let f = locate(
        &r.color,
        &r.depth,
        &spec.camera,
        rect,
        &LocateParams::default(),
    )
    .unwrap();
    let mut out = grasp::image::RgbImage::new(640 * 3, 480);
    grasp::image::imageops::replace(&mut out, &r.color, 0, 0);
    let seg = grasp::image::DynamicImage::ImageLuma8(f.segmentation.clone()).to_rgb8();
    grasp::image::imageops::replace(&mut out, &seg, 640, 0);
    let m = grasp::image::DynamicImage::ImageLuma8(f.mask.clone()).to_rgb8();
    grasp::image::imageops::replace(&mut out, &m, 1280, 0);
    out.save(format!("{dir}/scene{i}.png")).unwrap();
}
