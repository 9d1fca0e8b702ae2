//! Locating rendered targets.

use grasp::grabcut::Rect;
use grasp::render::demo_scene;
use grasp::{LocateParams, locate};

/// The operator's box: the target's visible extent grown by `grow` on each side.
pub(crate) fn operator_box(b: (u32, u32, u32, u32), grow: f64, w: u32, h: u32) -> Rect {
    let (x, y, bw, bh) = b;
    let (gx, gy) = ((f64::from(bw) * grow) as u32, (f64::from(bh) * grow) as u32);
    let x0 = x.saturating_sub(gx);
    let y0 = y.saturating_sub(gy);
    let x1 = (x + bw + gx).min(w);
    let y1 = (y + bh + gy).min(h);
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}

#[test]
fn the_demo_bottle_is_found_within_8_mm() {
    let spec = demo_scene();
    let r = spec.render();
    let b = r.target_box.expect("the bottle is visible");
    let rect = operator_box(b, 0.15, spec.camera.width, spec.camera.height);
    let found = locate(
        &r.color,
        &r.depth,
        &spec.camera,
        rect,
        &LocateParams::default(),
    )
    .unwrap();
    let err = found.base_xyz - r.target_centroid;
    let plain = found.plain_base_xyz.unwrap() - r.target_centroid;
    println!(
        "ours {err:?} plain {plain:?} height {} yaw {} times {:?}",
        found.geometry.height, found.geometry.yaw, found.times
    );
    assert!(err.iter().all(|e| e.abs() < 0.008), "{err:?}");
    assert!((found.geometry.height - 0.10).abs() < 0.008);
}
