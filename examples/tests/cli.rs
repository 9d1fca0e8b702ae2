//! Runs the `grasp` binary as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn grasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .output()
        .expect("the grasp binary runs")
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("grasp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn json(out: &Output) -> serde_json::Value {
    let s = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(s.lines().last().expect("one line")).expect("JSON on stdout")
}

/// One line `error: ...` on stderr, the given exit code, no panic.
fn assert_error(out: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(err.starts_with("error: "), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "stderr: {err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(!err.contains("panicked"));
    assert!(out.stdout.is_empty());
}

#[test]
fn threshold_on_the_shipped_image() {
    let bin = tmp("bin.png");
    let out = grasp(&[
        "threshold",
        "--image",
        data("segmented.png").to_str().unwrap(),
        "--out",
        bin.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let t = v["threshold"].as_f64().unwrap();
    assert!(t > 0.0 && t < 255.0);
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    // The carton spans columns 120..~228 and rows 80..190.
    let c = v["centroid"].as_array().unwrap();
    let (u, v_) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
    assert!(
        (140.0..200.0).contains(&u) && (110.0..160.0).contains(&v_),
        "{u} {v_}"
    );
    // The written mask has exactly the reported number of foreground pixels.
    let mask = image::open(&bin).unwrap().to_luma8();
    let fg = mask.pixels().filter(|p| p.0[0] == 255).count() as u64;
    assert_eq!(fg, v["foreground_pixels"].as_u64().unwrap());
    assert!(mask.pixels().all(|p| p.0[0] == 0 || p.0[0] == 255));
}

#[test]
fn otsu_method() {
    let out = grasp(&[
        "threshold",
        "--image",
        data("segmented.png").to_str().unwrap(),
        "--method",
        "otsu",
    ]);
    assert!(out.status.success());
    let v = json(&out);
    assert!(v["iterations"].is_null());
    assert_eq!(v["threshold"].as_f64().unwrap().fract(), 0.0);
}

#[test]
fn constant_image_has_no_foreground() {
    let path = tmp("flat.png");
    image::RgbImage::from_pixel(5, 4, image::Rgb([9, 9, 9]))
        .save(&path)
        .unwrap();
    let out = grasp(&["threshold", "--image", path.to_str().unwrap()]);
    assert!(out.status.success());
    let v = json(&out);
    assert_eq!(v["threshold"].as_f64(), Some(9.0));
    assert_eq!(v["foreground_pixels"].as_u64(), Some(0));
    assert!(v["centroid"].is_null());
}

#[test]
fn bad_invocations_exit_2_with_one_line() {
    let missing = tmp("does-not-exist.png");
    assert_error(
        &grasp(&["threshold", "--image", missing.to_str().unwrap()]),
        2,
        "does-not-exist.png",
    );
    let not_image = tmp("not-an-image.png");
    std::fs::write(&not_image, b"hello, not a png").unwrap();
    assert_error(
        &grasp(&["threshold", "--image", not_image.to_str().unwrap()]),
        2,
        "not-an-image.png",
    );
    let truncated = tmp("truncated.png");
    let full = std::fs::read(data("segmented.png")).unwrap();
    std::fs::write(&truncated, &full[..full.len() / 3]).unwrap();
    assert_error(
        &grasp(&["threshold", "--image", truncated.to_str().unwrap()]),
        2,
        "truncated.png",
    );
    assert_error(&grasp(&["threshold"]), 2, "--image");
    assert_error(
        &grasp(&["threshold", "--image", "x.png", "--method", "bogus"]),
        2,
        "bogus",
    );
    assert_error(&grasp(&["no-such-command"]), 2, "no-such-command");
}

#[test]
fn help_succeeds() {
    let out = grasp(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("threshold"));
    let out = grasp(&["threshold", "--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("--method"));
}
