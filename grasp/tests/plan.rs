//! Planning the grasp of a located target.

use grasp::Error;
use grasp::kinematics::SerialChain;
use grasp::render::demo_scene;
use grasp::trajectory::{Limits, PlanOptions, SegmentKind};

use crate::locate::locate_default;

fn paper_start() -> Vec<f64> {
    [0.0f64, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

#[test]
fn the_demo_grasp_is_planned_clear_and_valid() {
    let spec = demo_scene();
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.15).unwrap();
    let found = locate_default(&spec, &r, rect);
    let scene = grasp::scene_of(
        &found,
        &spec.camera,
        &r.depth,
        &grasp::ObstacleParams::default(),
    );
    // The red box and the blue ball are in the scene as balls of depth points.
    assert!(scene.obstacles.len() > 10, "{}", scene.obstacles.len());
    let arm = SerialChain::eod5();
    let plan = grasp::plan(
        &found,
        &spec.camera,
        &r.depth,
        &arm,
        &paper_start(),
        &PlanOptions::default(),
    )
    .unwrap();
    let descend = plan
        .segments()
        .iter()
        .find(|s| s.kind == SegmentKind::Descend)
        .unwrap();
    let at_e = arm.fk(&plan.state_at(descend.t1).q).unwrap();
    assert!((at_e.translation.vector - found.base_xyz.coords).norm() < 1e-9);
    // Jaws across the located yaw.
    let x = at_e.rotation * nalgebra::Vector3::x();
    let yaw = found.geometry.yaw;
    assert!((x.x * yaw.sin() - x.y * yaw.cos()).abs() < 1e-9);
    plan.validate(&arm, &Limits::for_chain(&arm, 0.5, 1.0), 0.01, 1e-4)
        .unwrap();
}

#[test]
fn a_target_out_of_reach_is_an_error() {
    let spec = demo_scene();
    let r = spec.render().unwrap();
    let rect = r.operator_box(0.15).unwrap();
    let mut found = locate_default(&spec, &r, rect);
    found.base_xyz.x += 2.0;
    let e = grasp::plan(
        &found,
        &spec.camera,
        &r.depth,
        &SerialChain::eod5(),
        &paper_start(),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Trajectory(grasp::trajectory::Error::Unreachable { .. })
        ),
        "{e}"
    );
}
