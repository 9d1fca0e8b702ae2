//! The DIMACS max-flow reader, then both solvers on what it accepts.
#![no_main]

use grabcut::maxflow::{MaxFlow, dimacs};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(p) = dimacs::read_limited(data, 1 << 16) else {
        return;
    };
    if let Ok(mut b) = dimacs::to_graph::<i64>(&p) {
        let _ = b.graph.maxflow();
    }
    if let Ok(mut b) = dimacs::to_grid::<i32>(&p) {
        let _ = b.graph.maxflow();
    }
});
