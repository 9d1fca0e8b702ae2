//! Integration tests of the trajectory crate: segments, splines, lines, plans.

mod common;
mod line;
mod plan;
mod segments;
