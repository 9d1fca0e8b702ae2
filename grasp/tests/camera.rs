//! The camera model and camera.json.

use grasp::{Camera, Error};
use nalgebra::{Isometry3, Point3};

fn parse(s: &str) -> Result<Camera, Error> {
    Camera::from_json(&serde_json::from_str(s).unwrap())
}

#[test]
fn projection_round_trips_and_behind_is_none() {
    let cam = Camera::new(
        640,
        480,
        600.0,
        610.0,
        320.0,
        240.0,
        0.001,
        Isometry3::identity(),
    )
    .unwrap();
    for p in [Point3::new(0.2, -0.1, 0.8), Point3::new(-1.0, 2.0, 3.0)] {
        let px = cam.project(&p).unwrap();
        assert!((cam.back_project(px.x, px.y, p.z) - p).norm() < 1e-12);
    }
    assert!(cam.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    assert!(cam.project(&Point3::new(0.0, 0.0, 0.0)).is_none());
    assert!(cam.project(&Point3::new(f64::NAN, 0.0, 1.0)).is_none());
}

#[test]
fn camera_json_with_intrinsics_or_k() {
    let a = parse(r#"{"width": 640, "height": 480, "fx": 615.0, "fy": 615.0, "cx": 319.5, "cy": 239.5, "depth_scale": 0.001,
        "base_from_camera": [[1,0,0,0.1],[0,1,0,0],[0,0,1,0.5],[0,0,0,1]], "extra": "ignored"}"#).unwrap();
    assert_eq!(a.fx, 615.0);
    assert!((a.centre_in_base() - Point3::new(0.1, 0.0, 0.5)).norm() < 1e-12);
    let b = parse(r#"{"width": 640, "height": 480, "k": [615, 0, 319.5, 0, 615, 239.5, 0, 0, 1], "depth_scale": 0.001}"#).unwrap();
    assert_eq!((b.fy, b.cx), (615.0, 319.5));
}

#[test]
fn bad_camera_json_names_the_field() {
    let cases = [
        (
            r#"{"height": 480, "fx": 1, "fy": 1, "cx": 1, "cy": 1, "depth_scale": 0.001}"#,
            "width",
        ),
        (
            r#"{"width": 640, "height": 480, "fx": -1, "fy": 1, "cx": 1, "cy": 1, "depth_scale": 0.001}"#,
            "fx",
        ),
        (
            r#"{"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 900, "cy": 1, "depth_scale": 0.001}"#,
            "principal point",
        ),
        (
            r#"{"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 1, "cy": 1}"#,
            "depth_scale",
        ),
        (
            r#"{"width": 640, "height": 480, "fx": 1, "fy": "a", "cx": 1, "cy": 1, "depth_scale": 0.001}"#,
            "fy",
        ),
        (
            r#"{"width": 640, "height": 480, "k": [1, 2, 3], "depth_scale": 0.001}"#,
            "\"k\"",
        ),
        (
            r#"{"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 1, "cy": 1, "depth_scale": 0.001, "base_from_camera": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#,
            "rotation",
        ),
        (
            r#"{"width": 0.5, "height": 480, "fx": 1, "fy": 1, "cx": 1, "cy": 1, "depth_scale": 0.001}"#,
            "width",
        ),
    ];
    for (json, needle) in cases {
        let e = parse(json).unwrap_err();
        assert!(
            matches!(e, Error::Camera(_)) && e.to_string().contains(needle),
            "{json}: {e}"
        );
    }
}
