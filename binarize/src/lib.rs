#![doc = include_str!("../README.md")]

mod components;
mod error;
mod gray;
mod histogram;
mod moments;
mod threshold;

pub use components::{Components, Connectivity, largest_component};
pub use error::{Error, Result};
pub use gray::{luma, to_gray, to_gray_into};
pub use histogram::Histogram;
pub use moments::{CentralMoments, Ellipse, Moments, NormalizedMoments, to_lower_left};
pub use threshold::{
    IterativeThreshold, iterative_level, otsu_level, threshold, threshold_into, threshold_mut,
};

/// The image crate, re-exported: its buffer types appear in every signature here.
pub use image;
/// nalgebra, re-exported: centroids are `nalgebra::Point2<f64>`.
pub use nalgebra;
