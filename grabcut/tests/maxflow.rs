//! Max-flow against a reference solver, cut properties, reuse, grids, overflow,
//! DIMACS.

use grabcut::Error;
use grabcut::maxflow::{
    EdgeId, Graph, GridConnectivity, GridGraph, MaxFlow, NodeId, Segment, dimacs,
};
use proptest::prelude::*;

/// A random graph: `n` nodes, terminal capacities, edges `(u, v, cap, rev)`.
#[derive(Debug, Clone)]
struct Spec {
    n: usize,
    terminals: Vec<(i64, i64)>,
    edges: Vec<(usize, usize, i64, i64)>,
}

fn spec(max_nodes: usize, max_cap: i64) -> impl Strategy<Value = Spec> {
    (2..=max_nodes).prop_flat_map(move |n| {
        let terms = prop::collection::vec((0..=max_cap, 0..=max_cap), n);
        let edges = prop::collection::vec((0..n, 0..n, 0..=max_cap, 0..=max_cap), 0..=3 * n);
        (Just(n), terms, edges).prop_map(|(n, terminals, edges)| Spec {
            n,
            terminals,
            edges: edges.into_iter().filter(|e| e.0 != e.1).collect(),
        })
    })
}

/// Edmonds-Karp on a dense matrix, nodes n (source) and n + 1 (sink).
fn reference_maxflow(s: &Spec) -> i64 {
    let n = s.n + 2;
    let (src, snk) = (s.n, s.n + 1);
    let mut cap = vec![vec![0i64; n]; n];
    for (i, &(a, b)) in s.terminals.iter().enumerate() {
        cap[src][i] += a;
        cap[i][snk] += b;
    }
    for &(u, v, c, r) in &s.edges {
        cap[u][v] += c;
        cap[v][u] += r;
    }
    let mut flow = 0;
    loop {
        let mut prev = vec![usize::MAX; n];
        prev[src] = src;
        let mut queue = std::collections::VecDeque::from([src]);
        while let Some(u) = queue.pop_front() {
            for v in 0..n {
                if prev[v] == usize::MAX && cap[u][v] > 0 {
                    prev[v] = u;
                    queue.push_back(v);
                }
            }
        }
        if prev[snk] == usize::MAX {
            return flow;
        }
        let mut b = i64::MAX;
        let mut v = snk;
        while v != src {
            b = b.min(cap[prev[v]][v]);
            v = prev[v];
        }
        let mut v = snk;
        while v != src {
            cap[prev[v]][v] -= b;
            cap[v][prev[v]] += b;
            v = prev[v];
        }
        flow += b;
    }
}

fn build_i64(s: &Spec) -> (Graph<i64>, Vec<EdgeId>) {
    let mut g = Graph::new();
    g.try_add_nodes(s.n).unwrap();
    for (i, &(a, b)) in s.terminals.iter().enumerate() {
        g.set_terminal_capacities(NodeId::new(i as u32), a, b)
            .unwrap();
    }
    let ids = s
        .edges
        .iter()
        .map(|&(u, v, c, r)| {
            g.add_edge(NodeId::new(u as u32), NodeId::new(v as u32), c, r)
                .unwrap()
        })
        .collect();
    (g, ids)
}

/// The capacity of the cut given by the graph's segments, on the spec's capacities.
fn cut_capacity<G: MaxFlow<i64>>(g: &G, s: &Spec) -> i64 {
    let side = |i: usize| g.segment(NodeId::new(i as u32)).unwrap();
    let mut c = 0;
    for (i, &(a, b)) in s.terminals.iter().enumerate() {
        match side(i) {
            Segment::Source => c += b,
            Segment::Sink => c += a,
        }
    }
    for &(u, v, cu, cv) in &s.edges {
        match (side(u), side(v)) {
            (Segment::Source, Segment::Sink) => c += cu,
            (Segment::Sink, Segment::Source) => c += cv,
            _ => {}
        }
    }
    c
}

/// Flow conservation and capacity bounds, from the residuals.
fn check_flow(g: &Graph<i64>, s: &Spec, ids: &[EdgeId]) -> Result<(), TestCaseError> {
    let mut excess = vec![0i64; s.n];
    for (i, &(a, b)) in s.terminals.iter().enumerate() {
        let (rs, rt) = g.terminal_residuals(NodeId::new(i as u32)).unwrap();
        // The terminal flows: what the source gives minus what goes to the sink.
        // Only the net s -> i minus i -> t is observable (common parts are folded).
        prop_assert!(rs >= 0 && rt >= 0 && (rs == 0 || rt == 0));
        prop_assert!(rs <= a.max(b) + a && rt <= b + a.max(b));
        excess[i] += (a - rs) - (b - rt);
    }
    for (k, &(u, v, c, r)) in s.edges.iter().enumerate() {
        let (ru, rv) = g.edge_residuals(ids[k]).unwrap();
        prop_assert!(ru >= 0 && rv >= 0, "negative residual");
        prop_assert_eq!(ru + rv, c + r, "pair sum changed");
        let f = c - ru; // net flow u -> v
        prop_assert!(f <= c && -f <= r, "capacity exceeded");
        excess[u] -= f;
        excess[v] += f;
    }
    for (i, e) in excess.iter().enumerate() {
        prop_assert_eq!(*e, 0, "flow not conserved at node {}", i);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn bk_equals_reference_and_its_cut(s in spec(10, 20)) {
        let (mut g, ids) = build_i64(&s);
        let f = g.maxflow().unwrap();
        prop_assert_eq!(f, reference_maxflow(&s));
        prop_assert_eq!(cut_capacity(&g, &s), f);
        check_flow(&g, &s, &ids)?;
    }

    /// Push-relabel gives the reference flow, its cut, and a conserved flow
    /// within the capacities (its excess returned); BK then continues from
    /// it: after random capacity changes, a re-solve equals a fresh solve.
    #[test]
    fn push_relabel_equals_reference_and_bk_continues_from_it(
        s in spec(12, 20),
        changes in prop::collection::vec((any::<prop::sample::Index>(), 0i64..=20, 0i64..=20), 0..6),
    ) {
        let (mut g, ids) = build_i64(&s);
        let f = g.maxflow_push_relabel().unwrap();
        prop_assert_eq!(f, reference_maxflow(&s));
        prop_assert_eq!(g.flow(), f);
        prop_assert_eq!(cut_capacity(&g, &s), f);
        check_flow(&g, &s, &ids)?;
        let mut s2 = s.clone();
        for (at, a, b) in &changes {
            let i = at.index(s.n);
            s2.terminals[i] = (*a, *b);
            g.set_terminal_capacities(NodeId::new(i as u32), *a, *b).unwrap();
        }
        // (After a lowered capacity the terminal residuals are
        // reparameterised, so `check_flow`'s bounds do not apply.)
        let f2 = g.maxflow().unwrap();
        prop_assert_eq!(f2, reference_maxflow(&s2));
        prop_assert_eq!(cut_capacity(&g, &s2), f2);
    }

    /// The DIMACS path merges parallel and reverse arcs and folds terminal
    /// arcs whatever their order in the file: written with the source first,
    /// the sink last, each edge as two arcs, the arcs shuffled, plus arcs
    /// that carry nothing (self-loops, into the source, out of the sink) and
    /// one from source to sink, it gives the reference flow.
    #[test]
    fn dimacs_files_in_any_arc_order_give_the_reference_flow(
        s in spec(10, 20),
        seed in any::<u64>(),
        direct in 0i64..5,
    ) {
        // DIMACS ids: the source 1, graph node i is i + 2, the sink n + 2.
        let (src, snk) = (1, s.n + 2);
        let mut arcs = vec![(src, snk, direct), (2, 2, 7), (2, src, 7), (snk, 2, 7)];
        for (i, &(a, b)) in s.terminals.iter().enumerate() {
            arcs.push((src, i + 2, a));
            arcs.push((i + 2, snk, b));
        }
        for &(u, v, c, r) in &s.edges {
            arcs.push((u + 2, v + 2, c));
            arcs.push((v + 2, u + 2, r));
        }
        let mut draw = xorshift(seed | 1);
        for k in (1..arcs.len()).rev() {
            arcs.swap(k, draw(k as i64) as usize);
        }
        let mut text = format!("p max {} {}\nn {src} s\nn {snk} t\n", s.n + 2, arcs.len());
        for (u, v, c) in &arcs {
            text += &format!("a {u} {v} {c}\n");
        }
        let p = dimacs::read(text.as_bytes()).unwrap();
        let mut built = dimacs::to_graph::<i64>(&p).unwrap();
        let f = built.graph.maxflow().unwrap() + built.constant;
        prop_assert_eq!(f, reference_maxflow(&s) + direct);
    }

    #[test]
    fn integer_and_float_capacities_agree(s in spec(10, 20)) {
        let (mut gi, _) = build_i64(&s);
        let mut gf = Graph::<f64>::new();
        gf.try_add_nodes(s.n).unwrap();
        let mut g32 = Graph::<i32>::new();
        g32.try_add_nodes(s.n).unwrap();
        let mut gf32 = Graph::<f32>::new();
        gf32.try_add_nodes(s.n).unwrap();
        for (i, &(a, b)) in s.terminals.iter().enumerate() {
            let node = NodeId::new(i as u32);
            gf.set_terminal_capacities(node, a as f64, b as f64).unwrap();
            g32.set_terminal_capacities(node, a as i32, b as i32).unwrap();
            gf32.set_terminal_capacities(node, a as f32, b as f32).unwrap();
        }
        for &(u, v, c, r) in &s.edges {
            let (u, v) = (NodeId::new(u as u32), NodeId::new(v as u32));
            gf.add_edge(u, v, c as f64, r as f64).unwrap();
            g32.add_edge(u, v, c as i32, r as i32).unwrap();
            gf32.add_edge(u, v, c as f32, r as f32).unwrap();
        }
        let f = gi.maxflow().unwrap();
        prop_assert_eq!(gf.maxflow().unwrap(), f as f64);
        prop_assert_eq!(g32.maxflow().unwrap(), f);
        prop_assert_eq!(gf32.maxflow().unwrap(), f as f64);
        for i in 0..s.n {
            let n = NodeId::new(i as u32);
            prop_assert_eq!(gi.segment(n), g32.segment(n));
            prop_assert_eq!(gi.segment(n), gf.segment(n));
        }
    }

    #[test]
    fn reused_solve_equals_fresh_solve(
        s in spec(10, 20),
        changes in prop::collection::vec((any::<prop::sample::Index>(), 0i64..=20, 0i64..=20, any::<bool>()), 1..12),
    ) {
        let (mut g, ids) = build_i64(&s);
        g.maxflow().unwrap();
        let mut s2 = s.clone();
        for (idx, a, b, on_edge) in changes {
            if on_edge && !s2.edges.is_empty() {
                let k = idx.index(s2.edges.len());
                s2.edges[k].2 = a;
                s2.edges[k].3 = b;
                g.set_edge_capacities(ids[k], a, b).unwrap();
            } else {
                let i = idx.index(s2.n);
                s2.terminals[i] = (a, b);
                g.set_terminal_capacities(NodeId::new(i as u32), a, b).unwrap();
            }
        }
        let reused = g.maxflow().unwrap();
        let (mut fresh, _) = build_i64(&s2);
        let expected = fresh.maxflow().unwrap();
        prop_assert_eq!(reused, expected);
        prop_assert_eq!(reused, reference_maxflow(&s2));
        prop_assert_eq!(cut_capacity(&g, &s2), reused);
        // Flow conservation in terms of the original terminal capacities does not
        // hold after an edge was reparameterised (part of its flow was moved to the
        // terminals); the residuals must still be consistent.
        for (k, &(_, _, c, r)) in s2.edges.iter().enumerate() {
            let (ru, rv) = g.edge_residuals(ids[k]).unwrap();
            prop_assert!(ru >= 0 && rv >= 0);
            prop_assert_eq!(ru + rv, c + r);
        }
        // A third solve with nothing changed finds nothing more.
        prop_assert_eq!(g.maxflow().unwrap(), reused);
        // Solving again with fresh trees from the same residual graph agrees.
        prop_assert_eq!(g.maxflow_fresh().unwrap(), reused);
    }

    #[test]
    fn grid_equals_general_graph(w in 1u32..20, h in 1u32..20, eight in any::<bool>(), seed in any::<u64>()) {
        let conn = if eight { GridConnectivity::Eight } else { GridConnectivity::Four };
        let mut grid = GridGraph::<i64>::new_2d(w, h, conn).unwrap();
        let mut s = Spec { n: (w * h) as usize, terminals: vec![], edges: vec![] };
        let mut r = seed | 1;
        let mut next = move |m: i64| { r ^= r << 13; r ^= r >> 7; r ^= r << 17; (r % (m as u64 + 1)) as i64 };
        for i in 0..s.n {
            let (a, b) = (next(30), next(30));
            s.terminals.push((a, b));
            grid.set_terminal_capacities(NodeId::new(i as u32), a, b).unwrap();
        }
        for y in 0..h {
            for x in 0..w {
                for (dir, &(dx, dy, _)) in conn.directions().iter().enumerate().step_by(2) {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 { continue; }
                    let (c, rc) = (next(15), next(15));
                    let u = (x + w * y) as usize;
                    let v = (nx as u32 + w * ny as u32) as usize;
                    grid.set_neighbor_capacities(NodeId::new(u as u32), dir, c, rc).unwrap();
                    s.edges.push((u, v, c, rc));
                }
            }
        }
        let f = grid.maxflow().unwrap();
        prop_assert_eq!(f, reference_maxflow(&s));
        prop_assert_eq!(cut_capacity(&grid, &s), f);
        // Reuse on the grid: change some t-links and compare with a fresh graph.
        for i in (0..s.n).step_by(3) {
            let (a, b) = (next(30), next(30));
            s.terminals[i] = (a, b);
            grid.set_terminal_capacities(NodeId::new(i as u32), a, b).unwrap();
        }
        let f2 = grid.maxflow().unwrap();
        prop_assert_eq!(f2, reference_maxflow(&s));
        prop_assert_eq!(cut_capacity(&grid, &s), f2);
    }

    #[test]
    fn bulk_edge_setter_equals_the_per_node_one(
        w in 1u32..20, h in 1u32..20, d in 1u32..4, conn in 0usize..3, seed in any::<u64>(),
    ) {
        let conn = [GridConnectivity::Four, GridConnectivity::Eight, GridConnectivity::Six][conn];
        let make = || if conn == GridConnectivity::Six {
            GridGraph::<i32>::new_3d(w, h, d).unwrap()
        } else {
            GridGraph::<i32>::new_2d(w, h, conn).unwrap()
        };
        let (mut bulk, mut single) = (make(), make());
        let n = bulk.node_count();
        let mut r = seed | 1;
        let mut next = move |m: u64| { r ^= r << 13; r ^= r >> 7; r ^= r << 17; (r % (m + 1)) as i32 };
        // Round 0 before any solve, round 1 after one (flow kept where it fits).
        for _round in 0..2 {
            for i in 0..n as u32 {
                let (a, b) = (next(40), next(40));
                bulk.set_terminal_capacities(NodeId::new(i), a, b).unwrap();
                single.set_terminal_capacities(NodeId::new(i), a, b).unwrap();
            }
            for dir in 0..conn.directions().len() {
                let caps: Vec<i32> = (0..n).map(|_| next(20)).collect();
                bulk.set_all_neighbor_capacities(dir, &caps).unwrap();
                for (i, &c) in caps.iter().enumerate() {
                    let node = NodeId::new(i as u32);
                    match single.set_neighbor_capacities(node, dir, c, c) {
                        Ok(()) | Err(grabcut::Error::OutsideGrid { .. }) => {}
                        Err(e) => panic!("{e}"),
                    }
                }
            }
            for i in 0..n as u32 {
                for dir in 0..conn.directions().len() {
                    let node = NodeId::new(i);
                    prop_assert_eq!(
                        bulk.neighbor_capacities(node, dir).ok(),
                        single.neighbor_capacities(node, dir).ok()
                    );
                }
            }
            prop_assert_eq!(bulk.maxflow().unwrap(), single.maxflow().unwrap());
        }
        prop_assert!(bulk.set_all_neighbor_capacities(0, &[1]).is_err() || n == 1);
        prop_assert!(bulk.set_all_neighbor_capacities(9, &vec![1; n]).is_err());
        prop_assert!(bulk.set_all_neighbor_capacities(0, &vec![-1; n]).is_err() || w == 1);
    }
}

#[test]
fn grid_3d_matches_reference() {
    let (w, h, d) = (3u32, 3u32, 3u32);
    let mut g = GridGraph::<i32>::new_3d(w, h, d).unwrap();
    let mut s = Spec {
        n: 27,
        terminals: vec![],
        edges: vec![],
    };
    for i in 0..27u32 {
        let (a, b) = ((i * 7 % 11) as i64, (i * 5 % 13) as i64);
        s.terminals.push((a, b));
        g.set_terminal_capacities(NodeId::new(i), a as i32, b as i32)
            .unwrap();
    }
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                let u = x + w * (y + h * z);
                for (dir, (dx, dy, dz)) in [(0usize, (1, 0, 0)), (2, (0, 1, 0)), (4, (0, 0, 1))] {
                    let (nx, ny, nz) = (x + dx, y + dy, z + dz);
                    if nx >= w || ny >= h || nz >= d {
                        continue;
                    }
                    let v = nx + w * (ny + h * nz);
                    let (c, r) = (((u + v) % 4) as i64, ((u * v) % 3) as i64);
                    g.set_neighbor_capacities(NodeId::new(u), dir, c as i32, r as i32)
                        .unwrap();
                    s.edges.push((u as usize, v as usize, c, r));
                }
            }
        }
    }
    let f = g.maxflow().unwrap();
    assert_eq!(f, reference_maxflow(&s));
}

#[test]
fn integer_overflow_is_an_error_not_a_wrap() {
    // Two disjoint paths of 2e9 each: the flow (4e9) needs more than i32; it is
    // counted in i64 and is right.
    let mut g = Graph::<i32>::new();
    let a = g.add_node();
    let b = g.add_node();
    g.set_terminal_capacities(a, 2_000_000_000, 2_000_000_000)
        .unwrap();
    g.set_terminal_capacities(b, 2_000_000_000, 2_000_000_000)
        .unwrap();
    assert_eq!(g.maxflow().unwrap(), 4_000_000_000);
    // An edge whose two capacities overflow i32.
    let err = g.add_edge(a, b, i32::MAX, 1).unwrap_err();
    assert!(matches!(err, Error::Overflow { .. }), "{err}");
    // i64: terminal capacities whose folded flow overflows are refused when set.
    let mut g = Graph::<i64>::new();
    g.try_add_nodes(3).unwrap();
    g.set_terminal_capacities(NodeId::new(0), i64::MAX / 2, i64::MAX / 2)
        .unwrap();
    g.set_terminal_capacities(NodeId::new(1), i64::MAX / 2, i64::MAX / 2)
        .unwrap();
    let r = g.set_terminal_capacities(NodeId::new(2), i64::MAX / 2, i64::MAX / 2);
    assert!(matches!(r, Err(Error::Overflow { .. })), "{r:?}");
    // ... and so is a flow that overflows while solving.
    let mut g = Graph::<i64>::new();
    g.try_add_nodes(2).unwrap();
    g.set_terminal_capacities(NodeId::new(0), i64::MAX, 0)
        .unwrap();
    g.set_terminal_capacities(NodeId::new(1), i64::MAX, 0)
        .unwrap();
    let t = g.add_node();
    g.set_terminal_capacities(t, 0, i64::MAX).unwrap();
    g.add_edge(NodeId::new(0), t, i64::MAX, 0).unwrap();
    let u = g.add_node();
    g.set_terminal_capacities(u, 0, i64::MAX).unwrap();
    g.add_edge(NodeId::new(1), u, i64::MAX, 0).unwrap();
    let r = g.maxflow();
    assert!(matches!(r, Err(Error::Overflow { .. })), "{r:?}");
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut g = Graph::<f64>::new();
    let a = g.add_node();
    assert!(matches!(
        g.add_edge(a, NodeId::new(5), 1.0, 1.0),
        Err(Error::NodeOutOfRange { node: 5, nodes: 1 })
    ));
    assert!(matches!(
        g.add_edge(a, a, 1.0, 1.0),
        Err(Error::SelfLoop { node: 0 })
    ));
    assert!(matches!(
        g.set_terminal_capacities(a, -1.0, 0.0),
        Err(Error::InvalidCapacity { .. })
    ));
    assert!(matches!(
        g.set_terminal_capacities(a, f64::NAN, 0.0),
        Err(Error::InvalidCapacity { .. })
    ));
    assert!(matches!(
        g.set_terminal_capacities(a, f64::INFINITY, 0.0),
        Err(Error::InvalidCapacity { .. })
    ));
    assert!(matches!(
        g.set_edge_capacities(EdgeId::new(0), 1.0, 1.0),
        Err(Error::EdgeOutOfRange { .. })
    ));
    assert_eq!(g.segment(NodeId::new(9)), None);
    assert!(matches!(
        GridGraph::<i32>::new_2d(0, 5, GridConnectivity::Four),
        Err(Error::GridSize { .. })
    ));
    let mut grid = GridGraph::<i32>::new_2d(2, 2, GridConnectivity::Four).unwrap();
    assert!(matches!(
        grid.set_neighbor_capacities(NodeId::new(1), 0, 1, 1),
        Err(Error::OutsideGrid { .. })
    ));
    assert!(matches!(
        grid.set_neighbor_capacities(NodeId::new(0), 4, 1, 1),
        Err(Error::NoSuchDirection { .. })
    ));
    assert!(matches!(
        grid.set_terminal_capacities(NodeId::new(4), 1, 1),
        Err(Error::NodeOutOfRange { .. })
    ));
}

#[test]
fn dimacs_round_trip_and_build() {
    let text = "c example\np max 6 9\nn 5 s\nn 6 t\na 5 1 10\na 5 2 4\na 1 2 3\na 2 1 1\na 1 3 5\na 2 4 6\na 3 6 7\na 4 6 8\na 5 6 2\n";
    let p = dimacs::read(text.as_bytes()).unwrap();
    let mut out = Vec::new();
    dimacs::write(&p, &mut out).unwrap();
    assert_eq!(dimacs::read(&out[..]).unwrap(), p);
    let mut built = dimacs::to_graph::<i32>(&p).unwrap();
    let f = built.graph.maxflow().unwrap() + built.constant;
    // s->1 10, s->2 4; 1->3 5 -> t 7; 2->4 6 -> t 8; 1<->2; s->t 2.
    // Paths: s-1-3-t 5, s-2-4-t 4, s-1-2-4-t min(10-5, 3, 6-4) = 2; plus 2 direct = 13.
    assert_eq!(f, 13);
    let cut = built.cut_bytes::<i32>(&p);
    assert_eq!(cut.len(), 7);
    assert_eq!(cut[4], b'0');
    assert_eq!(cut[5], b'1');
}

#[test]
fn dimacs_arc_lines_in_any_spelling_read_alike() {
    // The same arcs written plainly and in forms only the general reader
    // takes (a sign, a tab, CRLF, leading zeros, 19 digits, leading blanks).
    let head = "p max 4 5\nn 1 s\nn 4 t\n";
    let plain = format!("{head}a 1 2 3\na 1 3 2\na 2 3 1\na 2 4 2\na 3 4 3\n");
    let mixed = format!(
        "{head}a +1 2 3\na\t1\t3\t2\r\na 02 3 0000000000000000001\n  a 2 4 2\na 3 4 3   \n"
    );
    let (a, b) = (
        dimacs::read(plain.as_bytes()).unwrap(),
        dimacs::read(mixed.as_bytes()).unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(a.arcs.len(), 5);
    // A line that is not UTF-8 is named, plain arc lines before it or not.
    let mut bad = plain.into_bytes();
    bad.extend_from_slice(b"a 1 2 \xff\n");
    match dimacs::read(&bad[..]) {
        Err(Error::Dimacs { line: 9, message }) => assert!(message.contains("UTF-8"), "{message}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dimacs_errors_name_the_line() {
    let cases = [
        ("p max 3 1\nn 1 s\nn 3 t\na 1 4 5\n", 4, "out of range"),
        ("p max 3 1\nn 1 s\nn 3 t\na 1 2 -5\n", 4, "negative"),
        ("p max 3 1\nn 1 s\nn 3 t\na 1 2 x\n", 4, "not an integer"),
        ("a 1 2 3\n", 1, "before the 'p' line"),
        ("p max 3 2\nn 1 s\nn 3 t\na 1 2 5\n", 0, "declares 2 arcs"),
        ("p max 3 0\nn 1 s\n", 0, "no sink"),
        ("p max 3 0\nn 1 s\nn 1 t\n", 0, "same node"),
        ("p max 3 0\nq\n", 2, "unknown line"),
        ("p min 3 0\n", 1, "expected 'p max"),
        // Found by the dimacs fuzz target: a header declaring 888 888 818 arcs
        // made the reader reserve gigabytes before reading any.
        (
            "\tp\t\t\tmax \t\t\t \t\t\t\t \t8888\t888888818\n",
            0,
            "no source",
        ),
        ("p max 100000000 0\nn 1 s\nn 2 t\n", 1, "above the limit"),
        // Arc lines the plain-form shortcut passes on to the general reader.
        ("p max 3 1\nn 1 s\nn 3 t\na 1 2 5 6\n", 4, "extra fields"),
        ("p max 3 1\nn 1 s\nn 3 t\na 1 2\n", 4, "missing capacity"),
        ("p max 3 1\nn 1 s\nn 3 t\na 0 2 5\n", 4, "out of range"),
        ("p max 3 1\nn 1 s\nn 3 t\nab 1 2 5\n", 4, "unknown line"),
        (
            "p max 3 1\nn 1 s\nn 3 t\na 1 2 \u{e9}\n",
            4,
            "not an integer",
        ),
    ];
    for (text, line, needle) in cases {
        match dimacs::read(text.as_bytes()) {
            Err(Error::Dimacs { line: l, message }) => {
                assert_eq!(l, line, "{text:?}: {message}");
                assert!(message.contains(needle), "{message:?} lacks {needle:?}");
            }
            other => panic!("{text:?} gave {other:?}"),
        }
    }
}

#[test]
fn hand_built_problems_are_checked_before_building() {
    let ok = dimacs::Problem {
        nodes: 3,
        source: 0,
        sink: 2,
        arcs: vec![(0, 1, 4), (1, 2, 3)],
    };
    let mut built = dimacs::to_graph::<i32>(&ok).unwrap();
    assert_eq!(built.graph.maxflow().unwrap(), 3);
    let cases = [
        (
            dimacs::Problem {
                arcs: vec![(0, 3, 4)],
                ..ok.clone()
            },
            "out of range",
        ),
        (
            dimacs::Problem {
                arcs: vec![(0, 1, -4)],
                ..ok.clone()
            },
            "negative",
        ),
        (
            dimacs::Problem {
                sink: 0,
                ..ok.clone()
            },
            "distinct",
        ),
        (
            dimacs::Problem {
                source: 5,
                ..ok.clone()
            },
            "distinct",
        ),
    ];
    for (p, needle) in cases {
        for result in [
            dimacs::to_graph::<i32>(&p).map(|_| ()),
            dimacs::to_grid::<i32>(&p).map(|_| ()),
        ] {
            match result {
                Err(Error::Dimacs { line: 0, message }) => {
                    assert!(message.contains(needle), "{message:?} lacks {needle:?}")
                }
                other => panic!("{p:?} gave {other:?}"),
            }
        }
    }
}

#[test]
fn dimacs_grid_detection() {
    // A 3x2 4-connected grid, nodes 1..6, s = 7, t = 8.
    let mut text = String::from("p max 8 18\nn 7 s\nn 8 t\n");
    let mut m = 0;
    for y in 0..2u32 {
        for x in 0..3u32 {
            let i = 1 + x + 3 * y;
            if x + 1 < 3 {
                text += &format!("a {i} {} 3\na {} {i} 2\n", i + 1, i + 1);
                m += 2;
            }
            if y + 1 < 2 {
                text += &format!("a {i} {} 1\na {} {i} 4\n", i + 3, i + 3);
                m += 2;
            }
        }
    }
    text += "a 7 1 9\na 6 8 9\n";
    m += 2;
    let text = text.replace("p max 8 18", &format!("p max 8 {m}"));
    let p = dimacs::read(text.as_bytes()).unwrap();
    let mut grid = dimacs::to_grid::<i32>(&p).unwrap();
    assert_eq!(grid.graph.dimensions(), (3, 2, 1));
    let mut general = dimacs::to_graph::<i32>(&p).unwrap();
    let fg = grid.graph.maxflow().unwrap();
    assert_eq!(fg, general.graph.maxflow().unwrap());
    assert_eq!(grid.cut_bytes::<i32>(&p), general.cut_bytes::<i32>(&p));
    // Not a grid: an arc joining nodes 1 and 5 (offset 4 in a 3-wide grid).
    let bad = "p max 8 1\nn 7 s\nn 8 t\na 1 6 1\n";
    let p = dimacs::read(bad.as_bytes()).unwrap();
    assert!(dimacs::to_grid::<i32>(&p).is_err());
}

/// A DIMACS problem of `nodes` nodes, terminals included, from its arc lines.
fn dimacs_problem(nodes: u32, s: u32, t: u32, arcs: &[String]) -> dimacs::Problem {
    let text = format!(
        "p max {nodes} {}\nn {s} s\nn {t} t\n{}\n",
        arcs.len(),
        arcs.join("\n")
    );
    dimacs::read(text.as_bytes()).unwrap()
}

/// `p` built as a grid of extents `dims` and as a general graph: a positive
/// flow, the same in both, and the same cut. Returns both, solved.
fn assert_grid_matches_general(
    p: &dimacs::Problem,
    dims: (u32, u32, u32),
) -> (GridGraph<i32>, Graph<i32>) {
    let mut grid = dimacs::to_grid::<i32>(p).unwrap();
    assert_eq!(grid.graph.dimensions(), dims);
    let mut general = dimacs::to_graph::<i32>(p).unwrap();
    let flow = grid.graph.maxflow().unwrap();
    assert!(flow > 0);
    assert_eq!(flow, general.graph.maxflow().unwrap());
    assert_eq!(grid.cut_bytes::<i32>(p), general.cut_bytes::<i32>(p));
    (grid.graph, general.graph)
}

#[test]
fn dimacs_grid_detection_with_the_terminals_among_the_nodes() {
    // A 10x4 8-connected grid whose terminals have ids 8 and 25: an arc
    // across either has a file-id offset 1 or 2 more than its grid offset.
    let (w, h, s, t) = (10u32, 4u32, 8u32, 25u32);
    let id = |i: u32| 1 + i + u32::from(i + 1 >= s) + u32::from(i + 2 >= t);
    let mut arcs = Vec::new();
    let cap = |a: u32, b: u32| 1 + (a * 7 + b * 13) % 9;
    for y in 0..h {
        for x in 0..w {
            let i = x + w * y;
            let mut join = |j: u32| {
                arcs.push(format!("a {} {} {}", id(i), id(j), cap(i, j)));
                arcs.push(format!("a {} {} {}", id(j), id(i), cap(j, i)));
            };
            if x + 1 < w {
                join(i + 1);
            }
            if y + 1 < h {
                join(i + w);
                if x + 1 < w {
                    join(i + w + 1);
                }
                if x > 0 {
                    join(i + w - 1);
                }
            }
            if i % 3 == 0 {
                arcs.push(format!("a {s} {} {}", id(i), cap(i, 1)));
            }
            if i % 5 == 1 {
                arcs.push(format!("a {} {t} {}", id(i), cap(i, 2)));
            }
        }
    }
    let p = dimacs_problem(w * h + 2, s, t, &arcs);
    let (grid, _) = assert_grid_matches_general(&p, (w, h, 1));
    assert_eq!(grid.connectivity(), GridConnectivity::Eight);
    // A graph whose arcs have 13 offsets is refused before it is reduced.
    let many: String = (2..15).map(|v| format!("a 1 {v} 1\n")).collect();
    let p = dimacs::read(format!("p max 16 13\nn 15 s\nn 16 t\n{many}").as_bytes()).unwrap();
    match dimacs::to_grid::<i32>(&p) {
        Err(Error::NotAGrid { reason }) => assert!(reason.contains("more than 12"), "{reason}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dimacs_3d_grid_equals_the_general_graph() {
    // A 5 x 4 x 3 6-connected grid, capacities differing each way, so the
    // build must give every arc its own direction and node (its coordinates
    // are counted along the sorted edges, across rows and slices).
    let (w, h, d) = (5u32, 4u32, 3u32);
    let n = w * h * d;
    let (s, t) = (n + 1, n + 2);
    let cap = |a: u32, b: u32| 1 + (a * 31 + b * 17) % 11;
    let mut arcs = Vec::new();
    for i in 0..n {
        let (x, y, z) = (i % w, (i / w) % h, i / (w * h));
        for (ok, j) in [
            (x + 1 < w, i + 1),
            (y + 1 < h, i + w),
            (z + 1 < d, i + w * h),
        ] {
            if ok {
                arcs.push(format!("a {} {} {}", i + 1, j + 1, cap(i, j)));
                arcs.push(format!("a {} {} {}", j + 1, i + 1, cap(j, i)));
            }
        }
        if z == 0 {
            arcs.push(format!("a {s} {} {}", i + 1, 3 + i % 7));
        }
        if z == d - 1 || i % 9 == 4 {
            arcs.push(format!("a {} {t} {}", i + 1, 2 + i % 5));
        }
    }
    let p = dimacs_problem(n + 2, s, t, &arcs);
    let (grid, general) = assert_grid_matches_general(&p, (w, h, d));
    for i in 0..n {
        let node = NodeId::new(i);
        assert_eq!(grid.segment(node), general.segment(node), "node {i}");
    }
}

#[test]
fn to_best_takes_the_grid_solver_for_grids_only() {
    // A w x h 4-connected grid of n-links, node ids from 1, s and t last.
    let grid = |w: u32, h: u32, extra: &str| {
        let n = w * h;
        let (s, t) = (n + 1, n + 2);
        let mut arcs: Vec<String> = Vec::new();
        for i in 0..n {
            let (x, y) = (i % w, i / w);
            if x + 1 < w {
                arcs.push(format!("a {} {} {}", i + 1, i + 2, 1 + i % 4));
            }
            if y + 1 < h {
                arcs.push(format!("a {} {} {}", i + 1, i + 1 + w, 1 + i % 3));
            }
            arcs.push(format!("a {s} {} {}", i + 1, i % 5));
            arcs.push(format!("a {} {t} {}", i + 1, (i + 2) % 5));
        }
        if !extra.is_empty() {
            arcs.push(extra.to_string());
        }
        dimacs_problem(n + 2, s, t, &arcs)
    };
    let general_flow =
        |p: &dimacs::Problem| dimacs::to_graph::<i32>(p).unwrap().graph.maxflow().unwrap();
    // 20 x 12: a grid, stored in 24 x 16 with its padding.
    let p = grid(20, 12, "");
    match dimacs::to_best::<i32>(&p).unwrap() {
        dimacs::Backend::Grid(b) => {
            let mut b = *b;
            assert_eq!(b.graph.dimensions(), (20, 12, 1));
            assert_eq!(b.graph.maxflow().unwrap(), general_flow(&p));
        }
        other => panic!("{other:?}"),
    }
    // 200 x 1 and 1 x 200 are grids, but the padding would store 8x the
    // nodes; a 20 x 12 grid with one arc more, from a row's end to the next
    // row's start (offset 1, but not neighbours), is none. All three get the
    // general graph, with the same flow.
    let thin = [grid(200, 1, ""), grid(1, 200, "")];
    for p in &thin {
        assert!(dimacs::to_grid::<i32>(p).is_ok());
    }
    let wrapped = grid(20, 12, "a 20 21 5");
    assert!(matches!(
        dimacs::to_grid::<i32>(&wrapped),
        Err(Error::NotAGrid { .. })
    ));
    for p in thin.iter().chain([&wrapped]) {
        match dimacs::to_best::<i32>(p).unwrap() {
            dimacs::Backend::General(b) => {
                let mut b = *b;
                assert_eq!(b.graph.maxflow().unwrap(), general_flow(p))
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn sizes_past_32_bit_indices_and_non_grids_are_refused_up_front() {
    // Refused before allocating: these would need tens of GB.
    let mut g: Graph<i32> = Graph::new();
    assert!(matches!(
        g.try_add_nodes(u32::MAX as usize),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        GridGraph::<i32>::new_2d(70_000, 70_000, GridConnectivity::Eight),
        Err(Error::TooLarge { .. })
    ));
    // Node 1 joined to node 3 and node 2 to node 3 with different offsets per row: no grid.
    let p =
        dimacs::read("p max 5 3\nn 4 s\nn 5 t\na 1 2 1\na 1 3 1\na 2 1 1\n".as_bytes()).unwrap();
    assert!(
        matches!(dimacs::to_grid::<i32>(&p), Err(Error::NotAGrid { .. })),
        "{:?}",
        dimacs::to_grid::<i32>(&p).err()
    );
}

/// Replays a maxflow_graph fuzz input: the same operations on an i32 and an
/// i64 graph; while both accept every operation their flows must agree.
fn replay_i32_i64(data: &[u8]) {
    let cap = |b: u8| match b % 8 {
        0 => 0,
        1 => i32::MAX,
        2 => -1,
        3 => i32::MAX / 2 + 1,
        _ => i32::from(b),
    };
    let n = usize::from(data[0] % 16) + 1;
    let mut g32: Graph<i32> = Graph::new();
    let mut g64: Graph<i64> = Graph::new();
    let ids: Vec<NodeId> = (0..n).map(|_| (g32.add_node(), g64.add_node()).0).collect();
    let node = |i: usize| ids.get(i).copied().unwrap_or(NodeId::new(i as u32));
    let mut same = true;
    let check = |g32: &mut Graph<i32>, g64: &mut Graph<i64>, same: bool| {
        if let (true, Ok(a), Ok(b)) = (same, g32.maxflow(), g64.maxflow()) {
            assert_eq!(a, b, "i32 and i64 flows differ");
        }
    };
    for c in data[1..].chunks_exact(5) {
        let (u, v) = (usize::from(c[1]) % (n + 1), usize::from(c[2]) % (n + 1));
        let (a, b) = (cap(c[3]), cap(c[4]));
        match c[0] % 3 {
            0 => {
                let r32 = g32.add_edge(node(u), node(v), a, b).is_ok();
                let r64 = g64
                    .add_edge(node(u), node(v), i64::from(a), i64::from(b))
                    .is_ok();
                same &= r32 == r64;
            }
            1 => {
                let r32 = g32.set_terminal_capacities(node(u), a, b).is_ok();
                let r64 = g64
                    .set_terminal_capacities(node(u), i64::from(a), i64::from(b))
                    .is_ok();
                same &= r32 == r64;
            }
            _ => check(&mut g32, &mut g64, same),
        }
    }
    check(&mut g32, &mut g64, same);
}

#[test]
fn a_terminal_residual_of_i32_min_is_an_overflow_not_a_wrong_flow() {
    // Found by the maxflow_graph fuzz target: re-setting terminal capacities after
    // solves drove a sink residual to i32::MIN, whose negation wrapped, and the
    // i32 graph reported a max flow of -3221225347 where i64 gives 212.
    replay_i32_i64(include_bytes!("data/fuzz-maxflow-min-residual.bin"));
    let mut g: Graph<i32> = Graph::new();
    let (a, b) = (g.add_node(), g.add_node());
    g.add_edge(a, b, 5, 0).unwrap();
    g.set_terminal_capacities(b, 0, i32::MAX).unwrap();
    assert_eq!(g.maxflow().unwrap(), 0);
    // The source link's delta of -1 would take the residual to -MAX - 1.
    g.set_terminal_capacities(b, 0, i32::MAX).unwrap();
    assert!(g.maxflow().is_ok());
}

/// Uniform draws in `0..=m` from a xorshift generator seeded with `r`.
fn xorshift(mut r: u64) -> impl FnMut(i64) -> i64 {
    move |m: i64| {
        r ^= r << 13;
        r ^= r >> 7;
        r ^= r << 17;
        (r % (m as u64 + 1)) as i64
    }
}

/// An empty `w` x `h` (x `d` with [`GridConnectivity::Six`]) grid.
fn new_grid(conn: GridConnectivity, w: u32, h: u32, d: u32) -> GridGraph<i64> {
    if conn == GridConnectivity::Six {
        GridGraph::new_3d(w, h, d).unwrap()
    } else {
        GridGraph::new_2d(w, h, conn).unwrap()
    }
}

/// A random grid big enough to be solved in parts (2-D 4- and 8-connected, and
/// 3-D), against the general graph (the same edges): the same flow, a cut of
/// that capacity, every grid edge's residuals within its capacities; then
/// reused solves after terminal and edge changes against fresh general graphs.
#[test]
fn large_grids_solved_in_parts_equal_the_general_graph() {
    let mut next = xorshift(0x9e37_79b9_7f4a_7c15u64);
    let cases = [
        (GridConnectivity::Four, 300u32, 240u32, 1u32),
        (GridConnectivity::Eight, 260, 270, 1),
        (GridConnectivity::Six, 42, 40, 44),
    ];
    for (conn, w, h, d) in cases {
        let mut grid = new_grid(conn, w, h, d);
        let n = (w * h * d) as usize;
        assert!(n >= 1 << 14, "the case must be large enough to be split");
        let mut s = Spec {
            n,
            terminals: vec![],
            edges: vec![],
        };
        for i in 0..n {
            // Mostly weak terminals, so the flow has to travel.
            let (a, b) = ((next(40) - 30).max(0), (next(40) - 30).max(0));
            s.terminals.push((a, b));
            grid.set_terminal_capacities(NodeId::new(i as u32), a, b)
                .unwrap();
        }
        let mut edges = vec![];
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    let dirs = conn.directions().iter().enumerate().step_by(2);
                    for (dir, &(dx, dy, dz)) in dirs {
                        let (nx, ny, nz) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                        if nx < 0
                            || ny < 0
                            || nz < 0
                            || nx >= w.into()
                            || ny >= h.into()
                            || nz >= d.into()
                        {
                            continue;
                        }
                        let (c, rc) = (next(12), next(12));
                        let u = x + w * (y + h * z);
                        let v = nx as u32 + w * (ny as u32 + h * nz as u32);
                        grid.set_neighbor_capacities(NodeId::new(u), dir, c, rc)
                            .unwrap();
                        s.edges.push((u as usize, v as usize, c, rc));
                        edges.push((u, dir));
                    }
                }
            }
        }
        let f = grid.maxflow().unwrap();
        let (mut general, _) = build_i64(&s);
        assert_eq!(f, general.maxflow().unwrap(), "{conn:?}");
        assert!(f > 0);
        assert_eq!(cut_capacity(&grid, &s), f, "{conn:?}");
        for (k, &(u, dir)) in edges.iter().enumerate() {
            let (ru, rv) = grid.neighbor_residuals(NodeId::new(u), dir).unwrap();
            let (_, _, c, rc) = s.edges[k];
            assert!(ru >= 0 && rv >= 0 && ru + rv == c + rc, "{conn:?} edge {k}");
        }
        // Reused solves (in parts too) after changes of terminals and edges;
        // in round 1 the terminals are set all at once (in parallel blocks).
        for round in 0..3 {
            for i in (round..n).step_by(5) {
                let (a, b) = ((next(40) - 30).max(0), (next(40) - 30).max(0));
                s.terminals[i] = (a, b);
                if round != 1 {
                    grid.set_terminal_capacities(NodeId::new(i as u32), a, b)
                        .unwrap();
                }
            }
            if round == 1 {
                grid.set_all_terminal_capacities(&s.terminals).unwrap();
            }
            for k in (round..edges.len()).step_by(7) {
                let (u, dir) = edges[k];
                let (c, rc) = (next(12), next(12));
                grid.set_neighbor_capacities(NodeId::new(u), dir, c, rc)
                    .unwrap();
                s.edges[k].2 = c;
                s.edges[k].3 = rc;
            }
            let f2 = grid.maxflow().unwrap();
            let (mut general, _) = build_i64(&s);
            assert_eq!(f2, general.maxflow().unwrap(), "{conn:?} reused {round}");
            assert_eq!(cut_capacity(&grid, &s), f2, "{conn:?} reused {round}");
        }
        // A fresh solve of the changed grid, in parts again, agrees.
        let f2 = grid.flow();
        assert_eq!(grid.maxflow_fresh().unwrap(), f2);
    }
}

/// The bulk setters, in parallel blocks of rows, build the same graph as the
/// node-by-node ones: every edge's capacities and the flow, on 2-D and 3-D
/// grids of several blocks.
#[test]
fn bulk_setters_equal_node_by_node() {
    let mut next = xorshift(0x2545_f491_4f6c_dd1du64);
    let cases = [
        (GridConnectivity::Four, 150u32, 250u32, 1u32),
        (GridConnectivity::Eight, 97, 301, 1),
        (GridConnectivity::Six, 30, 41, 29),
    ];
    for (conn, w, h, d) in cases {
        let (mut bulk, mut single) = (new_grid(conn, w, h, d), new_grid(conn, w, h, d));
        let n = (w * h * d) as usize;
        for dir in (0..conn.directions().len()).step_by(2) {
            let caps: Vec<i64> = (0..n).map(|_| next(12)).collect();
            bulk.set_all_neighbor_capacities(dir, &caps).unwrap();
            for (i, &c) in caps.iter().enumerate() {
                // Off-grid edges are refused one by one and ignored in bulk.
                let _ = single.set_neighbor_capacities(NodeId::new(i as u32), dir, c, c);
            }
        }
        let terminals: Vec<(i64, i64)> = (0..n)
            .map(|_| ((next(40) - 30).max(0), (next(40) - 30).max(0)))
            .collect();
        bulk.set_all_terminal_capacities(&terminals).unwrap();
        for (i, &(a, b)) in terminals.iter().enumerate() {
            single
                .set_terminal_capacities(NodeId::new(i as u32), a, b)
                .unwrap();
        }
        for i in 0..n as u32 {
            for dir in 0..conn.directions().len() {
                let (x, y) = (
                    bulk.neighbor_capacities(NodeId::new(i), dir).ok(),
                    single.neighbor_capacities(NodeId::new(i), dir).ok(),
                );
                assert_eq!(x, y, "{conn:?} node {i} direction {dir}");
            }
        }
        let f = single.maxflow().unwrap();
        assert!(f > 0);
        assert_eq!(bulk.maxflow().unwrap(), f, "{conn:?}");
    }
}

/// A large grid's solve, in a pool of `threads` threads: the flow, each
/// node's side, and every terminal and edge residual.
fn solve_in_pool(grid: &GridGraph<i64>, threads: usize) -> (i64, Vec<Segment>, Vec<(i64, i64)>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut g = grid.clone();
        let flow = g.maxflow().unwrap();
        let n = g.node_count() as u32;
        let mut residuals = Vec::new();
        for i in 0..n {
            residuals.push(g.terminal_residuals(NodeId::new(i)).unwrap());
            for dir in 0..g.connectivity().directions().len() {
                // Off-grid directions are refused: skipped.
                if let Ok(r) = g.neighbor_residuals(NodeId::new(i), dir) {
                    residuals.push(r);
                }
            }
        }
        (flow, g.segments().collect(), residuals)
    })
}

/// By default a large grid's residuals, not only its flow and cut, are the
/// same with one thread or two; with the adaptive split the flow and the cut
/// still are.
#[test]
fn thread_count_changes_no_residual_unless_the_split_is_adaptive() {
    let mut next = xorshift(0x2545_f491_4f6c_dd1d);
    let (w, h) = (220u32, 200u32);
    let mut grid = new_grid(GridConnectivity::Eight, w, h, 1);
    for i in 0..w * h {
        let (a, b) = ((next(90) - 50).max(0), (next(90) - 50).max(0));
        grid.set_terminal_capacities(NodeId::new(i), a, b).unwrap();
        for dir in (0..8).step_by(2) {
            let _ = grid.set_neighbor_capacities(NodeId::new(i), dir, next(30), next(30));
        }
    }
    let one = solve_in_pool(&grid, 1);
    assert_eq!(solve_in_pool(&grid, 2), one);
    grid.set_adaptive_split(true);
    let (flow, sides, _) = solve_in_pool(&grid, 2);
    assert_eq!((flow, sides), (one.0, one.1));
}

/// GENRMF-like frames (`a` x `a` nodes, strong arcs within a frame, weak
/// random ones between frames), random sparse graphs and a mix of both, big
/// enough for push-relabel's global relabels and gaps: the same flow as BK,
/// a cut of that capacity, a conserved flow within the capacities; then BK
/// continues from it after terminal changes, as from its own solve.
#[test]
fn push_relabel_equals_bk_on_larger_graphs() {
    let mut draw = xorshift(0x2545_f491_4f6c_dd1d);
    let genrmf = |a: usize, b: usize, draw: &mut dyn FnMut(i64) -> i64| {
        let n = a * a * b;
        let mut s = Spec {
            n,
            terminals: vec![(0, 0); n],
            edges: vec![],
        };
        let at = |f: usize, x: usize, y: usize| f * a * a + y * a + x;
        for f in 0..b {
            for y in 0..a {
                for x in 0..a {
                    let big = 100 * (a * a) as i64;
                    if x + 1 < a {
                        s.edges.push((at(f, x, y), at(f, x + 1, y), big, big));
                    }
                    if y + 1 < a {
                        s.edges.push((at(f, x, y), at(f, x, y + 1), big, big));
                    }
                    if f + 1 < b {
                        let (x2, y2) = (draw(a as i64 - 1) as usize, draw(a as i64 - 1) as usize);
                        s.edges
                            .push((at(f, x, y), at(f + 1, x2, y2), 1 + draw(99), 0));
                    }
                }
            }
        }
        s.terminals[0] = (i64::from(i32::MAX), 0);
        s.terminals[n - 1] = (0, i64::from(i32::MAX));
        s
    };
    let sparse = |n: usize, m: usize, draw: &mut dyn FnMut(i64) -> i64| {
        let mut s = Spec {
            n,
            terminals: (0..n)
                .map(|_| match draw(9) {
                    0 => (draw(500), 0),
                    1 => (0, draw(500)),
                    _ => (0, 0),
                })
                .collect(),
            edges: vec![],
        };
        while s.edges.len() < m {
            let (u, v) = (draw(n as i64 - 1) as usize, draw(n as i64 - 1) as usize);
            if u != v {
                s.edges.push((u, v, draw(100), draw(3) * draw(100)));
            }
        }
        s
    };
    let mut cases = vec![genrmf(6, 12, &mut draw), genrmf(9, 5, &mut draw)];
    cases.push(sparse(3000, 12_000, &mut draw));
    cases.push(sparse(800, 1600, &mut draw));
    let mut mixed = genrmf(5, 8, &mut draw);
    for t in mixed.terminals.iter_mut().skip(7).step_by(11) {
        *t = (draw(300), draw(300));
    }
    cases.push(mixed);
    for (k, s) in cases.iter().enumerate() {
        let (mut bk, _) = build_i64(s);
        let expected = bk.maxflow().unwrap();
        assert!(expected > 0, "case {k} has no flow to find");
        let (mut g, ids) = build_i64(s);
        let f = g.maxflow_push_relabel().unwrap();
        assert_eq!(f, expected, "case {k}");
        assert_eq!(cut_capacity(&g, s), f, "case {k}");
        check_flow(&g, s, &ids).unwrap_or_else(|e| panic!("case {k}: {e}"));
        let mut s2 = s.clone();
        for _ in 0..20 {
            let i = draw(s.n as i64 - 1) as usize;
            s2.terminals[i] = (draw(400), draw(400));
            g.set_terminal_capacities(NodeId::new(i as u32), s2.terminals[i].0, s2.terminals[i].1)
                .unwrap();
        }
        let (mut fresh, _) = build_i64(&s2);
        let f2 = g.maxflow().unwrap();
        assert_eq!(f2, fresh.maxflow().unwrap(), "case {k} reused");
        assert_eq!(cut_capacity(&g, &s2), f2, "case {k} reused");
    }
}

/// Push-relabel on i32, i64, f32 and f64 capacities of one integer-valued
/// graph: the same flow and the same cut.
#[test]
fn push_relabel_agrees_across_capacity_types() {
    fn solve<C: grabcut::maxflow::Capacity>(s: &Spec, c: impl Fn(i64) -> C) -> (f64, Vec<Segment>) {
        let mut g = Graph::<C>::new();
        g.try_add_nodes(s.n).unwrap();
        for (i, &(a, b)) in s.terminals.iter().enumerate() {
            g.set_terminal_capacities(NodeId::new(i as u32), c(a), c(b))
                .unwrap();
        }
        for &(u, v, cu, cv) in &s.edges {
            g.add_edge(NodeId::new(u as u32), NodeId::new(v as u32), c(cu), c(cv))
                .unwrap();
        }
        let f = g.maxflow_push_relabel().unwrap();
        let cut = (0..s.n)
            .map(|i| g.segment(NodeId::new(i as u32)).unwrap())
            .collect();
        (C::flow_as_f64(f), cut)
    }
    let mut draw = xorshift(77);
    let n = 1500;
    let s = Spec {
        n,
        terminals: (0..n)
            .map(|_| (draw(3) * draw(200), draw(3) * draw(200)))
            .collect(),
        edges: vec![],
    };
    let mut s = s;
    for _ in 0..6 * n {
        let (u, v) = (draw(n as i64 - 1) as usize, draw(n as i64 - 1) as usize);
        if u != v {
            s.edges.push((u, v, draw(60), draw(60)));
        }
    }
    let reference = solve(&s, |x| x);
    // BK's flow (Edmonds-Karp on a dense matrix would take too long here).
    let (mut bk, _) = build_i64(&s);
    assert_eq!(reference.0, bk.maxflow().unwrap() as f64);
    assert_eq!(solve(&s, |x| x as i32), reference);
    assert_eq!(solve(&s, |x| x as f32), reference);
    assert_eq!(solve(&s, |x| x as f64), reference);
}

/// Excesses that could outgrow the flow type are an error, never a wrapped
/// flow, found before anything changes: BK then solves the same graph.
#[test]
fn push_relabel_overflow_is_an_error_and_leaves_the_graph_as_it_was() {
    let mut g = Graph::<i64>::new();
    let (a, b, c, d) = (g.add_node(), g.add_node(), g.add_node(), g.add_node());
    g.set_terminal_capacities(a, i64::MAX, 0).unwrap();
    g.set_terminal_capacities(b, i64::MAX, 0).unwrap();
    g.add_edge(a, c, i64::MAX, 0).unwrap();
    g.add_edge(b, c, i64::MAX, 0).unwrap();
    g.add_edge(c, d, 5, 0).unwrap();
    g.set_terminal_capacities(d, 0, 7).unwrap();
    let e = g.maxflow_push_relabel().unwrap_err();
    assert!(matches!(e, Error::Overflow { .. }), "{e}");
    assert_eq!(g.maxflow().unwrap(), 5);
    // Within the bounds (one edge into c at i64::MAX), push-relabel solves.
    g.set_edge_capacities(EdgeId::new(1), 0, 0).unwrap();
    g.set_terminal_capacities(d, 0, 9).unwrap();
    g.set_terminal_capacities(b, 0, 0).unwrap();
    assert_eq!(g.maxflow_push_relabel().unwrap(), 5);
}
