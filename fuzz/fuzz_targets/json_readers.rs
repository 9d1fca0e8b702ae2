//! camera.json, arm.json and the 4x4 poses of the IK targets file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(v) = serde_json::from_slice::<serde_json::Value>(data) else {
        return;
    };
    let _ = grasp::Camera::from_json(&v);
    if let Ok(arm) = kinematics::Arm::from_json(&v) {
        let q = vec![0.1; arm.chain.dof()];
        let _ = arm.chain.fk(&q);
    }
    let _ = kinematics::pose_from_json(&v);
    if let Some(t) = v.get("T") {
        let _ = kinematics::pose_from_json(t);
    }
});
