//! IK and planning targets: NaN, infinities, far out of reach, exactly singular
//! (on the waist axis, fully stretched), any seed and height.
#![no_main]

use kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use kinematics::{IkMode, IkOptions, SerialChain, ToolAxis};
use libfuzzer_sys::fuzz_target;
use trajectory::{GraspTarget, PlanOptions, Scene, ToolOrientation, plan_grasp};

fn num(b: &[u8]) -> f64 {
    let raw = f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
    match b.first().copied().unwrap_or(0) % 8 {
        0 => raw, // anything, NaN and infinities included
        1 => 0.0,
        2 => 1.75, // the stretched arm's reach along one axis
        _ => f64::from(i16::from_le_bytes([b[1], b[2]])) / 8000.0,
    }
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 8 * 10 {
        return;
    }
    let v: Vec<f64> = data.chunks_exact(8).take(10).map(num).collect();
    let arm = SerialChain::eod5();
    let p = Vector3::new(v[0], v[1], v[2]);
    let a = Vector3::new(v[3], v[4], -1.0);
    let _ = kinematics::eod5_ik(&p, &a, v[5], &kinematics::EOD5_LIMITS);
    let seed = [v[5], v[6], v[7], v[8], v[9]];
    let _ = kinematics::eod5_ik_nearest(&p, &a, &seed, &kinematics::EOD5_LIMITS);
    let pose = Isometry3::from_parts(Translation3::from(p), UnitQuaternion::identity());
    let mut o = IkOptions::default();
    o.restarts = 2;
    o.max_iterations = 20;
    let _ = arm.ik(&pose, &seed, IkMode::PositionAndAxis(ToolAxis::Z), &o);
    let _ = arm.ik(&pose, &seed, IkMode::Pose, &o);
    let target = GraspTarget {
        position: p,
        height: v[9],
        orientation: ToolOrientation {
            approach: a,
            yaw: Some(v[8]),
        },
    };
    if let Ok(plan) = plan_grasp(
        &arm,
        &seed,
        &target,
        &Scene::default(),
        &PlanOptions::default(),
    ) {
        assert!(plan.duration().is_finite());
    }
});
