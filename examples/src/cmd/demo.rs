//! `grasp demo`: the whole job on the embedded scene, no files needed.
//!
//! Renders the paper-like scene (a green bottle on a table about 1 m ahead of
//! the arm), locates the bottle from a box around it, plans the grasp with the
//! eod5 arm from the paper's start pose, and writes into the output folder:
//! `color.png`, `depth.png` (16-bit, mm), `camera.json`, `fig11.png` (filtered
//! image and box, segmentation, binary image, centroid), `fig13.png` (joint
//! angles and velocities, tool path), `plan.json`; prints a one-line JSON report
//! with the grasp point's error against the scene's true centroid.

use std::path::PathBuf;

use grasp::kinematics::SerialChain;
use grasp::render::demo_scene;
use grasp::trajectory::PlanOptions;
use grasp::{LocateParams, locate};
use serde_json::json;

use crate::cli_error::CliError;

/// Arguments of `grasp demo`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Output folder.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
}

fn fail(m: impl Into<String>) -> CliError {
    CliError::failure(m)
}

/// Runs the demo.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let t0 = std::time::Instant::now();
    let spec = demo_scene();
    let frame = spec.render().map_err(|e| fail(e.to_string()))?;
    let cam = &spec.camera;
    // The operator's box: the bottle grown by 15 % on every side.
    let rect = frame
        .operator_box(0.15)
        .ok_or_else(|| fail("the demo bottle is not visible"))?;
    let found = locate(
        &frame.color,
        &frame.depth,
        cam,
        rect,
        &LocateParams::default(),
    )
    .map_err(|e| fail(e.to_string()))?;
    let arm = SerialChain::eod5();
    let start: Vec<f64> = [0.0f64, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let mut options = PlanOptions::default();
    options.approach_period = Some(5.0);
    let plan = grasp::plan(&found, cam, &frame.depth, &arm, &start, &options)
        .map_err(|e| fail(e.to_string()))?;
    let seconds = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .map_err(|e| fail(format!("cannot create {}: {e}", args.out.display())))?;
    let path = |name: &str| args.out.join(name);
    let save = |img: &dyn Fn(&std::path::Path) -> Result<(), grasp::image::ImageError>,
                name: &str| {
        img(&path(name)).map_err(|e| fail(format!("cannot write {}: {e}", path(name).display())))
    };
    save(&|p| frame.color.save(p), "color.png")?;
    save(&|p| frame.depth.save(p), "depth.png")?;
    let px = cam.project(&found.camera_xyz).map(|p| (p.x, p.y));
    save(
        &|p| crate::viz::fig11(&frame.color, &found, rect, px).save(p),
        "fig11.png",
    )?;
    let fig13 = crate::cmd::plan::plot(&arm, &plan, 0.01)?;
    save(&|p| fig13.save(p), "fig13.png")?;
    let t = cam.base_from_camera.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|i| (0..4).map(|j| t[(i, j)]).collect())
        .collect();
    let camera_json = json!({"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy,
        "depth_scale": cam.depth_scale, "base_from_camera": rows});
    std::fs::write(path("camera.json"), camera_json.to_string() + "\n")
        .map_err(|e| fail(e.to_string()))?;
    std::fs::write(
        path("plan.json"),
        crate::cmd::plan::plan_json(&plan, 0.01)?.to_string() + "\n",
    )
    .map_err(|e| fail(e.to_string()))?;
    let truth = frame
        .target_centroid
        .ok_or_else(|| fail("the demo scene has no target"))?;
    let err = found.base_xyz - truth;
    let plain = found.plain_base_xyz.map(|p| (p - truth).map(|v| v * 1e3));
    println!(
        "{}",
        json!({
            "box": [rect.x, rect.y, rect.width, rect.height],
            "grasp_point_m": found.base_xyz.coords.as_slice(),
            "true_centroid_m": truth.coords.as_slice(),
            "error_mm": err.map(|v| v * 1e3).as_slice(),
            "error_3d_mm": err.norm() * 1e3,
            "plain_method_error_mm": plain.map(|p| p.as_slice().to_vec()),
            "height_m": found.geometry.height,
            "yaw_rad": found.geometry.yaw,
            "plan_duration_s": plan.duration(),
            "plan_adjustments": plan.adjustments.len(),
            "seconds": seconds,
            "out": args.out.display().to_string(),
        })
    );
    Ok(())
}
