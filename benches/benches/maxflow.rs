//! Max-flow: build and solve, fresh and reused, for the graph families of
//! `../shared/peers/maxflow/gen_graphs.py`, generated here from a seed (smaller,
//! so a run stays short): a GrabCut-like 8-connected image graph, random 4- and
//! 8-connected grids, and a 6-connected volume. Each on the general graph (`bk`)
//! and the implicit grid (`grid`). Beside them, a GENRMF graph (Goldberg's
//! frames: strong arcs within a frame, weak random ones between frames), the
//! kind BK is slow on, solved by BK and by push-relabel.

use std::hint::black_box;

use boxgrasp_benches::XorShift;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use grabcut::maxflow::{Graph, GridConnectivity, GridGraph, MaxFlow, NodeId};

/// A grid problem: extents, terminal capacities, and edges `(u, dir, cap, rev)`.
struct Problem {
    dims: (u32, u32, u32),
    conn: GridConnectivity,
    terminals: Vec<(i32, i32)>,
    edges: Vec<(u32, usize, u32, i32, i32)>,
}

fn problem(dims: (u32, u32, u32), conn: GridConnectivity, seed: u64, smooth: bool) -> Problem {
    let (w, h, d) = dims;
    let mut rng = XorShift::new(seed);
    let n = (w * h * d) as usize;
    let mut r = move |m: u64| (rng.next_u64() % m) as i32;
    // GrabCut-like: a blob of "foreground" in the middle, noisy t-links, strong
    // n-links except across the blob's border. Random: excess in -100..=100.
    let terminals = (0..n)
        .map(|i| {
            let (x, y) = (
                (i as u32 % w) as f64 / w as f64 - 0.5,
                ((i as u32 / w) % h) as f64 / h as f64 - 0.5,
            );
            if smooth {
                let inside = x * x + y * y < 0.09;
                let e = if inside { 60 } else { -60 } + r(81) - 40;
                if e > 0 { (e, 0) } else { (0, -e) }
            } else {
                let e = r(201) - 100;
                if e > 0 { (e, 0) } else { (0, -e) }
            }
        })
        .collect();
    let mut edges = Vec::new();
    let dirs = conn.directions();
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                let u = x + w * (y + h * z);
                for (dir, &(dx, dy, dz)) in dirs.iter().enumerate().step_by(2) {
                    let (nx, ny, nz) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                    if nx < 0
                        || ny < 0
                        || nz < 0
                        || nx >= w as i64
                        || ny >= h as i64
                        || nz >= d as i64
                    {
                        continue;
                    }
                    let v = nx as u32 + w * (ny as u32 + h * nz as u32);
                    let (c, rc) = if smooth {
                        let c = 20 + r(30);
                        (c, c)
                    } else {
                        (1 + r(50), 1 + r(50))
                    };
                    edges.push((u, dir, v, c, rc));
                }
            }
        }
    }
    Problem {
        dims,
        conn,
        terminals,
        edges,
    }
}

fn build_graph(p: &Problem) -> Graph<i32> {
    let mut g = Graph::with_capacity(p.terminals.len(), p.edges.len());
    g.try_add_nodes(p.terminals.len()).expect("fits");
    for (i, &(s, t)) in p.terminals.iter().enumerate() {
        g.set_terminal_capacities(NodeId::new(i as u32), s, t)
            .expect("valid");
    }
    for &(u, _, v, c, rc) in &p.edges {
        g.add_edge(NodeId::new(u), NodeId::new(v), c, rc)
            .expect("valid");
    }
    g.prepare();
    g
}

fn build_grid(p: &Problem) -> GridGraph<i32> {
    let (w, h, d) = p.dims;
    let mut g = if p.conn == GridConnectivity::Six {
        GridGraph::new_3d(w, h, d)
    } else {
        GridGraph::new_2d(w, h, p.conn)
    }
    .expect("valid grid");
    for (i, &(s, t)) in p.terminals.iter().enumerate() {
        g.set_terminal_capacities(NodeId::new(i as u32), s, t)
            .expect("valid");
    }
    for &(u, dir, _, c, rc) in &p.edges {
        g.set_neighbor_capacities(NodeId::new(u), dir, c, rc)
            .expect("valid");
    }
    g
}

/// New terminal capacities for about two thirds of the nodes, as a GrabCut
/// iteration changes them.
fn changes(p: &Problem, seed: u64) -> Vec<(u32, i32, i32)> {
    let mut rng = XorShift::new(seed);
    (0..p.terminals.len() as u32)
        .filter_map(|i| {
            let x = rng.next_u64();
            (!x.is_multiple_of(3)).then(|| {
                let (s, t) = p.terminals[i as usize];
                let jitter = (x >> 8) as i32 % 21 - 10;
                ((i), (s + jitter).max(0), (t - jitter).max(0))
            })
        })
        .collect()
}

fn bench_family<G: MaxFlow<i32> + Clone>(
    c: &mut Criterion,
    name: &str,
    p: &Problem,
    build: impl Fn(&Problem) -> G,
) {
    let mut group = c.benchmark_group(format!("maxflow/{name}"));
    group.sample_size(10);
    group.bench_function("build", |b| b.iter(|| black_box(build(p))));
    let built = build(p);
    group.bench_function("solve", |b| {
        b.iter_batched(
            || built.clone(),
            |mut g| black_box(g.maxflow().expect("no overflow")),
            BatchSize::LargeInput,
        )
    });
    let mut solved = built.clone();
    solved.maxflow().expect("no overflow");
    let delta = changes(p, 99);
    let apply = |g: &mut G| {
        for &(i, s, t) in &delta {
            g.set_terminal_capacities(NodeId::new(i), s, t)
                .expect("valid");
        }
    };
    group.bench_function("resolve_reuse", |b| {
        b.iter_batched(
            || {
                let mut g = solved.clone();
                apply(&mut g);
                g
            },
            |mut g| black_box(g.maxflow().expect("no overflow")),
            BatchSize::LargeInput,
        )
    });
    group.bench_function("resolve_fresh_trees", |b| {
        b.iter_batched(
            || {
                let mut g = solved.clone();
                apply(&mut g);
                g
            },
            |mut g| black_box(g.maxflow_fresh().expect("no overflow")),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

/// A GENRMF graph of `b` frames of `a` x `a` nodes: the source feeds the
/// first node, the sink drains the last.
fn genrmf(a: u32, b: u32, seed: u64) -> Graph<i32> {
    let mut rng = XorShift::new(seed);
    let n = a * a * b;
    let mut g = Graph::with_capacity(n as usize, 3 * n as usize);
    g.try_add_nodes(n as usize).expect("fits");
    let at = |f: u32, x: u32, y: u32| NodeId::new(f * a * a + y * a + x);
    let big = 100 * (a * a) as i32;
    for f in 0..b {
        for y in 0..a {
            for x in 0..a {
                if x + 1 < a {
                    g.add_edge(at(f, x, y), at(f, x + 1, y), big, big)
                        .expect("valid");
                }
                if y + 1 < a {
                    g.add_edge(at(f, x, y), at(f, x, y + 1), big, big)
                        .expect("valid");
                }
                if f + 1 < b {
                    let (x2, y2) = (
                        (rng.next_u64() % u64::from(a)) as u32,
                        (rng.next_u64() % u64::from(a)) as u32,
                    );
                    let cap = 1 + (rng.next_u64() % 100) as i32;
                    g.add_edge(at(f, x, y), at(f + 1, x2, y2), cap, 0)
                        .expect("valid");
                }
            }
        }
    }
    g.set_terminal_capacities(at(0, 0, 0), i32::MAX / 2, 0)
        .expect("valid");
    g.set_terminal_capacities(at(b - 1, a - 1, a - 1), 0, i32::MAX / 2)
        .expect("valid");
    g.prepare();
    g
}

fn maxflow(c: &mut Criterion) {
    let mut group = c.benchmark_group("maxflow/genrmf_16x16x32");
    group.sample_size(10);
    let g = genrmf(16, 32, 5);
    group.bench_function("bk", |b| {
        b.iter_batched(
            || g.clone(),
            |mut g| black_box(g.maxflow().expect("no overflow")),
            BatchSize::LargeInput,
        )
    });
    group.bench_function("push_relabel", |b| {
        b.iter_batched(
            || g.clone(),
            |mut g| black_box(g.maxflow_push_relabel().expect("no overflow")),
            BatchSize::LargeInput,
        )
    });
    group.finish();
    let families = [
        (
            "grabcut8_512",
            problem((512, 512, 1), GridConnectivity::Eight, 1, true),
        ),
        (
            "grid4_512",
            problem((512, 512, 1), GridConnectivity::Four, 2, false),
        ),
        (
            "grid8_512",
            problem((512, 512, 1), GridConnectivity::Eight, 3, false),
        ),
        (
            "vol6_64",
            problem((64, 64, 64), GridConnectivity::Six, 4, false),
        ),
    ];
    for (name, p) in &families {
        bench_family(c, &format!("{name}/bk"), p, build_graph);
        bench_family(c, &format!("{name}/grid"), p, build_grid);
    }
}

criterion_group!(benches, maxflow);
criterion_main!(benches);
