#![doc = include_str!("../README.md")]

mod collision;
mod error;
mod limits;
mod line;
mod plan;
mod poly;
mod spline;

pub use collision::{ArmBody, Contact, Obstacle};
pub use error::{Error, Result};
pub use limits::{DEFAULT_ACCELERATION, DEFAULT_VELOCITY, Limits};
pub use line::{CONTINUITY_STEP, LineRequest, LineSegment, MAX_LINE_POINTS, ToolOrientation};
pub use plan::{
    Adjustment, GraspTarget, MAX_SAMPLES, Motion, Plan, PlanOptions, Samples, Scene, Segment,
    SegmentKind, VALIDATION_DT, Validation, plan_grasp,
};
pub use poly::{JointSegment, Poly, Profile, State};
pub use spline::JointSpline;

/// The kinematics crate, re-exported: plans are made for its `SerialChain`.
pub use kinematics;
