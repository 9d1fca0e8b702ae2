//! Integration tests of the grabcut crate (one binary, one module per topic).

mod maxflow;
mod segment;
