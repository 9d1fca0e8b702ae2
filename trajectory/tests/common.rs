//! Shared fixtures.

use kinematics::SerialChain;
use nalgebra::Vector3;
use trajectory::{GraspTarget, ToolOrientation};

/// The paper's start pose, radians.
pub(crate) fn paper_start() -> Vec<f64> {
    [0.0f64, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

/// The paper's grasp: E = (1.02, 0.27, 0.12) m, d = 0.10 m, gripper down.
pub(crate) fn paper_target() -> GraspTarget {
    GraspTarget {
        position: Vector3::new(1.02, 0.27, 0.12),
        height: 0.10,
        orientation: ToolOrientation::default(),
    }
}

/// Tool point of `arm` at `q`.
pub(crate) fn tool(arm: &SerialChain, q: &[f64]) -> Vector3<f64> {
    arm.fk(q).unwrap().translation.vector
}
