#![doc = include_str!("../README.md")]

mod chain;
mod eod5;
mod error;
mod ik;
#[cfg(feature = "serde")]
mod json;
mod rng;
mod table;
mod trig;
#[cfg(feature = "urdf")]
mod urdf;

pub use chain::{Geometry, Joint, JointKind, MAX_JOINTS, SerialChain};
pub use eod5::{LIMITS as EOD5_LIMITS, eod5_ik, eod5_ik_nearest};
pub use error::{Error, Result};
pub use ik::{IkMode, IkOptions, IkSolution, ToolAxis, log_rotation};
#[cfg(feature = "serde")]
pub use json::{Arm, IkTarget, IkTargets, pose_from_json};
pub use table::{DEFAULT_TABLE_SIZE, IkSolver};

/// nalgebra, re-exported: poses are `nalgebra::Isometry3<f64>`.
pub use nalgebra;
