//! Integration tests of the facade.

mod camera;
mod locate;
mod plan;
