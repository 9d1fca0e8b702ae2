#![doc = include_str!("../README.md")]

mod camera;
mod error;
pub mod geometry;
mod locate;
mod plan;
pub mod render;

pub use camera::{Camera, look_at};
pub use error::{Error, Result};
pub use locate::{LocateParams, Located, StageTimes, locate};
pub use plan::{ObstacleParams, plan, scene_of};

/// The vision crates and the arm crates, re-exported under their short names.
pub use binarize;
pub use grabcut;
/// nalgebra and image, re-exported: their types appear in this crate's API.
pub use image;
pub use kinematics;
pub use nalgebra;
pub use trajectory;
