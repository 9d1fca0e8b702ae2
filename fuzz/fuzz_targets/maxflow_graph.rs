//! General graphs with extreme capacities (0, the type's maximum, negative
//! where not allowed), solved, changed and solved again with reuse. The same
//! operations go to an i32 and an i64 graph: while both accepted every
//! operation, their flows must agree (i32 may refuse what would overflow it).
#![no_main]

use grabcut::maxflow::{Graph, MaxFlow, NodeId};
use libfuzzer_sys::fuzz_target;

fn cap32(b: u8) -> i32 {
    match b % 8 {
        0 => 0,
        1 => i32::MAX,
        2 => -1,
        3 => i32::MAX / 2 + 1,
        _ => i32::from(b),
    }
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let n = usize::from(data[0] % 16) + 1;
    let mut g32: Graph<i32> = Graph::new();
    let mut g64: Graph<i64> = Graph::new();
    let nodes32: Vec<NodeId> = (0..n).map(|_| g32.add_node()).collect();
    let nodes64: Vec<NodeId> = (0..n).map(|_| g64.add_node()).collect();
    let mut ok = true;
    for c in data[1..].chunks_exact(5) {
        let (u, v) = (usize::from(c[1]) % (n + 1), usize::from(c[2]) % (n + 1)); // n is out of range
        let (a, b) = (cap32(c[3]), cap32(c[4]));
        let node = |ns: &[NodeId], i: usize| ns.get(i).copied().unwrap_or(NodeId::new(i as u32));
        match c[0] % 3 {
            0 => {
                let r32 = g32
                    .add_edge(node(&nodes32, u), node(&nodes32, v), a, b)
                    .is_ok();
                let r64 = g64
                    .add_edge(
                        node(&nodes64, u),
                        node(&nodes64, v),
                        i64::from(a),
                        i64::from(b),
                    )
                    .is_ok();
                // i64 accepting what i32 refuses is fine; the reverse is a bug.
                assert!(r64 || !r32, "i32 accepted an edge i64 refused");
                ok &= r32 == r64;
            }
            1 => {
                let r32 = g32.set_terminal_capacities(node(&nodes32, u), a, b).is_ok();
                let r64 = g64
                    .set_terminal_capacities(node(&nodes64, u), i64::from(a), i64::from(b))
                    .is_ok();
                assert!(r64 || !r32, "i32 accepted terminal capacities i64 refused");
                ok &= r32 == r64;
            }
            _ => {
                let (f32_, f64_) = (g32.maxflow(), g64.maxflow());
                if let (true, Ok(x), Ok(y)) = (ok, f32_, f64_) {
                    assert_eq!(i128::from(x), i128::from(y), "i32 and i64 flows differ");
                }
            }
        }
    }
    let (f32_, f64_) = (g32.maxflow(), g64.maxflow());
    if let (true, Ok(x), Ok(y)) = (ok, f32_, f64_) {
        assert_eq!(i128::from(x), i128::from(y), "i32 and i64 flows differ");
    }
});
