//! camera.json, arm.json, the IK targets file and its 4x4 poses.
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
    if let Ok(t) = kinematics::IkTargets::from_json(&v) {
        assert_eq!(t.targets.iter().map(|x| x.seed.len()).max().unwrap_or(t.arm.chain.dof()), t.arm.chain.dof());
    }
    if let Some(t) = v.get("T") {
        let _ = kinematics::pose_from_json(t);
    }
});
