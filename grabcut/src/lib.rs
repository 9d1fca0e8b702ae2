#![doc = include_str!("../README.md")]

mod error;
mod feature;
mod filter;
pub mod gmm;
pub mod kmeans;
pub mod maxflow;
mod palette;
mod parallel;
mod rng;
mod score;
mod segment;
mod simd;
mod support;
mod weights;

pub use error::{Error, Result};
pub use filter::bilateral_filter;
pub use gmm::{Gaussian, Gmm};
pub use kmeans::KMeansParams;
pub use segment::{
    CAPACITY_SCALE, DataTerm, Depth, DepthFeature, GrabCutParams, Init, Label, Neighbourhood, Rect,
    Segmentation, grabcut,
};

/// The image crate, re-exported: its buffers appear in this crate's signatures.
pub use image;
