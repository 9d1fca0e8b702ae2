#![doc = include_str!("../README.md")]

/// The vision crates and the arm crates, re-exported under their short names.
pub use binarize;
pub use grabcut;
pub use kinematics;
pub use trajectory;
