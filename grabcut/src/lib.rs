#![doc = include_str!("../README.md")]

mod error;
pub mod maxflow;

pub use error::{Error, Result};
