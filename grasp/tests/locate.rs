//! Locating rendered targets.

use grasp::grabcut::Rect;
use grasp::render::{DepthImage, demo_scene, varied_scene};
use grasp::render::{Rendered, SceneSpec};
use grasp::{Error, LocateParams, Located, locate};

/// `locate` with the default settings on a rendered frame.
pub(crate) fn locate_default(spec: &SceneSpec, r: &Rendered, rect: Rect) -> Located {
    locate(
        &r.color,
        &r.depth,
        &spec.camera,
        rect,
        &LocateParams::default(),
    )
    .unwrap()
}

#[test]
fn the_demo_bottle_is_found_within_8_mm_and_the_plain_method_is_not() {
    let spec = demo_scene();
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.15).unwrap();
    let found = locate_default(&spec, &r, rect);
    let truth = r.target_centroid.unwrap();
    let err = found.base_xyz - truth;
    assert!(err.iter().all(|e| e.abs() < 0.008), "{err:?}");
    assert!(
        (found.geometry.height - 0.10).abs() < 0.008,
        "{}",
        found.geometry.height
    );
    assert!(found.geometry.support_fitted);
    // The paper's plain point (the first surface the centroid ray meets) is short.
    let plain = found.plain_base_xyz.unwrap() - truth;
    assert!(plain.norm() > 0.02, "{plain:?}");
    // Same input, same output.
    let again = locate_default(&spec, &r, rect);
    assert_eq!(found.base_xyz, again.base_xyz);
    assert_eq!(found.mask, again.mask);
}

#[test]
fn varied_scenes_meet_the_papers_8_mm_bound() {
    // Shapes, poses, table-coloured targets (3, 7, 11) and occluded ones (4, 9).
    for i in 0..12 {
        let spec = varied_scene(i);
        let r = spec.render().unwrap();
        let rect = r.operator_box(0.15).unwrap();
        let found = locate_default(&spec, &r, rect);
        let truth = r.target_centroid.unwrap();
        let err = found.base_xyz - truth;
        assert!(err.iter().all(|e| e.abs() < 0.008), "scene {i}: {err:?}");
        assert!(
            (found.geometry.height - spec.objects[0].height()).abs() < 0.01,
            "scene {i}"
        );
    }
}

#[test]
fn a_turned_box_gives_the_yaw_of_its_narrow_side() {
    let mut spec = demo_scene();
    let yaw: f64 = 0.5;
    let z0 = spec.table.height;
    spec.objects[0] = grasp::render::Object::box_on(
        1.02,
        0.27,
        z0,
        nalgebra::Vector3::new(0.12, 0.04, 0.10),
        yaw,
        [40, 140, 60],
    );
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.15).unwrap();
    let found = locate_default(&spec, &r, rect);
    // The narrow side is the box's own y axis: yaw + pi/2, modulo pi.
    let want = yaw + std::f64::consts::FRAC_PI_2;
    let d = (found.geometry.yaw - want).rem_euclid(std::f64::consts::PI);
    let d = d.min(std::f64::consts::PI - d);
    assert!(d < 0.15, "yaw {} want {want} (mod pi)", found.geometry.yaw);
}

#[test]
fn bad_frames_are_typed_errors() {
    let spec = demo_scene();
    let r = spec.render().unwrap();
    let p = LocateParams::default();
    let rect = r.operator_box(0.15).unwrap();
    let small = DepthImage::new(320, 240);
    assert!(matches!(
        locate(&r.color, &small, &spec.camera, rect, &p),
        Err(Error::SizeMismatch { .. })
    ));
    let empty = DepthImage::new(640, 480);
    let e = locate(&r.color, &empty, &spec.camera, rect, &p).unwrap_err();
    assert!(
        matches!(e, Error::NoDepth { .. } | Error::Segmentation(_)),
        "{e}"
    );
    let mut rgb_only = LocateParams::default();
    rgb_only.depth_in_segmentation = false;
    assert!(matches!(
        locate(&r.color, &empty, &spec.camera, rect, &rgb_only),
        Err(Error::NoDepth { .. })
    ));
    // Outside the image, empty, covering the whole image.
    for bad in [
        Rect::new(700, 10, 20, 20),
        Rect::new(10, 10, 0, 20),
        Rect::new(0, 0, 640, 480),
    ] {
        let e = locate(&r.color, &r.depth, &spec.camera, bad, &p).unwrap_err();
        assert!(matches!(e, Error::Segmentation(_)), "{e}");
    }
    let mut cam = spec.camera.clone();
    cam.fx = f64::NAN;
    assert!(matches!(
        locate(&r.color, &r.depth, &cam, rect, &p),
        Err(Error::Camera(_))
    ));
}

#[test]
fn a_flat_target_is_no_target() {
    // A 2 mm "sticker" on the table: segmented by colour, but nothing stands on the support.
    let mut spec = demo_scene();
    let z0 = spec.table.height;
    spec.objects[0] = grasp::render::Object::box_on(
        1.02,
        0.27,
        z0,
        nalgebra::Vector3::new(0.08, 0.08, 0.002),
        0.0,
        [40, 140, 60],
    );
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.3).unwrap();
    let mut p = LocateParams::default();
    p.depth_in_segmentation = false;
    let e = locate(&r.color, &r.depth, &spec.camera, rect, &p).unwrap_err();
    assert!(matches!(e, Error::NoTarget(_)), "{e}");
}

#[test]
fn a_frame_above_the_pixel_limit_is_refused() {
    let spec = demo_scene();
    let r = spec.render().unwrap();
    let mut p = LocateParams::default();
    p.grabcut.max_pixels = 1000;
    let e = locate(
        &r.color,
        &r.depth,
        &spec.camera,
        r.operator_box(0.15).unwrap(),
        &p,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Segmentation(grasp::grabcut::Error::ImageTooLarge { .. })
        ),
        "{e}"
    );
}

#[test]
fn an_absurd_camera_is_refused_by_the_renderer() {
    let mut spec = demo_scene();
    spec.camera.width = 100_000;
    spec.camera.height = 100_000;
    assert!(matches!(spec.render(), Err(Error::TooLarge { .. })));
}

#[test]
fn a_long_box_seen_face_on_or_end_on_is_not_taken_as_square() {
    // 16 x 6 cm, 12 cm tall, its top visible, with the long side across the view
    // (the square-footprint rule would put the point 5 cm too deep) and along it.
    let view = (0.27f64 + 0.05).atan2(1.02 - 0.15); // camera to target, about z
    for yaw in [view + std::f64::consts::FRAC_PI_2, view] {
        let mut spec = demo_scene();
        let z0 = spec.table.height;
        let size = nalgebra::Vector3::new(0.16, 0.06, 0.12);
        spec.objects[0] = grasp::render::Object::box_on(1.02, 0.27, z0, size, yaw, [40, 140, 60]);
        let r = spec.render().unwrap();
        let found = locate_default(&spec, &r, r.operator_box(0.15).unwrap());
        let err = found.base_xyz - r.target_centroid.unwrap();
        assert!(err.iter().all(|e| e.abs() < 0.008), "yaw {yaw}: {err:?}");
    }
}
