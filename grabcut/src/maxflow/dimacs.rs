//! DIMACS max-flow files: reading (with line-numbered errors), writing, and
//! turning a file into a [`Graph`] or, when it is one, a [`GridGraph`].
//!
//! Format: `c` comment lines; one `p max N M`; `n ID s` and `n ID t`; `M` arc
//! lines `a U V CAP` (1-based ids, non-negative integer capacities).
//!
//! Semantics when building a graph: arcs `s -> v` and `v -> t` become terminal
//! capacities (summed); `s -> t` adds a constant to the flow; arcs into `s`, out
//! of `t` and self-loops carry no flow and are dropped; parallel arcs are summed
//! and `u -> v` is paired with `v -> u` into one edge.

use std::io::{BufRead, Write};

use super::capacity::Capacity;
use super::grid::padded_extents;
use super::{Graph, GridConnectivity, GridGraph, MaxFlow, NodeId, Segment};
use crate::error::{Error, Result};

/// A parsed DIMACS max-flow problem (ids 0-based here).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Number of nodes, terminals included.
    pub nodes: usize,
    /// The source.
    pub source: usize,
    /// The sink.
    pub sink: usize,
    /// Arcs `(tail, head, capacity)`.
    pub arcs: Vec<(u32, u32, i64)>,
}

fn err(line: usize, message: impl Into<String>) -> Error {
    Error::Dimacs {
        line,
        message: message.into(),
    }
}

fn parse_id(tok: Option<&str>, line: usize, nodes: usize, what: &str) -> Result<u32> {
    let tok = tok.ok_or_else(|| err(line, format!("missing {what}")))?;
    let id: u64 = tok
        .parse()
        .map_err(|_| err(line, format!("{what} {tok:?} is not a node id")))?;
    if id == 0 || id > nodes as u64 {
        return Err(err(
            line,
            format!("{what} {id} is out of range 1..={nodes}"),
        ));
    }
    Ok((id - 1) as u32)
}

/// An arc line in its plain form, `a U V CAP` with ASCII digits (at most 18
/// each) separated by spaces or tabs, read from its bytes: `(U, V, CAP)` as
/// written (ids 1-based), or `None` for any other line, which the general
/// reader then reads or reports. Nearly every line of a large file is one:
/// on the 13.5 M-arc coffee 1500 file, reading took 1.59-1.62 s by the
/// general reader alone and 0.72-0.74 s with this (three runs each).
fn plain_arc_line(line: &[u8]) -> Option<(u64, u64, i64)> {
    let rest = line.strip_prefix(b"a")?;
    let mut i = 0;
    let mut fields = [0u64; 3];
    for field in &mut fields {
        let gap = i;
        while rest.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
            i += 1;
        }
        let digits = i;
        while let Some(&b) = rest.get(i).filter(|b| b.is_ascii_digit()) {
            *field = *field * 10 + u64::from(b - b'0');
            i += 1;
        }
        if gap == digits || digits == i || i - digits > 18 {
            return None;
        }
    }
    let tail_blank = rest[i..]
        .iter()
        .all(|b| matches!(b, b' ' | b'\t' | b'\r' | b'\n'));
    tail_blank.then_some((fields[0], fields[1], fields[2] as i64))
}

/// Reads a DIMACS max-flow problem.
///
/// # Errors
/// [`Error::Dimacs`] naming the line: a missing or repeated `p max` line, a
/// malformed line, an id out of range, a negative or unparsable capacity, a
/// missing or repeated source or sink, the source equal to the sink, or an arc
/// count different from `M` (line 0: the whole file). I/O errors are reported as
/// [`Error::Dimacs`] too.
///
/// ```
/// use grabcut::maxflow::dimacs;
/// let text = "c tiny\np max 3 2\nn 1 s\nn 3 t\na 1 2 5\na 2 3 4\n";
/// let p = dimacs::read(text.as_bytes())?;
/// assert_eq!((p.nodes, p.source, p.sink, p.arcs.len()), (3, 0, 2, 2));
/// assert!(dimacs::read("p max 2 1\nn 1 s\nn 2 t\na 1 3 5\n".as_bytes()).is_err());
/// # Ok::<(), grabcut::Error>(())
/// ```
pub fn read<R: BufRead>(reader: R) -> Result<Problem> {
    read_limited(reader, DEFAULT_MAX_NODES)
}

/// The largest node count [`read`] accepts: 2^26 (67 million; a solver needs
/// tens of bytes a node, so a few GB). Use [`read_limited`] for more, or less.
pub const DEFAULT_MAX_NODES: u64 = 1 << 26;

/// [`read`] with another limit on the declared node count: a 'p' line declaring
/// more nodes is refused before anything is allocated for them. Memory for arcs
/// grows with the arcs actually read, whatever the 'p' line declares.
///
/// # Errors
/// As [`read`], and [`Error::Dimacs`] on the 'p' line when N exceeds `max_nodes`.
pub fn read_limited<R: BufRead>(mut reader: R, max_nodes: u64) -> Result<Problem> {
    let mut nodes = 0usize;
    let mut declared_arcs = 0usize;
    let mut have_p = false;
    let (mut source, mut sink) = (None, None);
    let mut arcs = Vec::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| err(line_no + 1, format!("cannot read: {e}")))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let ids = 1..=nodes as u64;
        if have_p
            && let Some((u, v, cap)) = plain_arc_line(&buf)
            && ids.contains(&u)
            && ids.contains(&v)
        {
            arcs.push(((u - 1) as u32, (v - 1) as u32, cap));
            continue;
        }
        let line = std::str::from_utf8(&buf)
            .map_err(|_| err(line_no, "cannot read: stream did not contain valid UTF-8"))?
            .trim();
        let mut toks = line.split_ascii_whitespace();
        let Some(kind) = toks.next() else { continue };
        match kind {
            "c" => continue,
            "p" => {
                if have_p {
                    return Err(err(line_no, "second 'p' line"));
                }
                if toks.next() != Some("max") {
                    return Err(err(line_no, "expected 'p max N M'"));
                }
                let n: u64 = toks
                    .next()
                    .and_then(|t| t.parse().ok())
                    .ok_or_else(|| err(line_no, "expected 'p max N M': bad N"))?;
                let m: u64 = toks
                    .next()
                    .and_then(|t| t.parse().ok())
                    .ok_or_else(|| err(line_no, "expected 'p max N M': bad M"))?;
                if n < 2 {
                    return Err(err(
                        line_no,
                        format!("N = {n}: a max-flow problem needs at least 2 nodes"),
                    ));
                }
                if n > u64::from(u32::MAX - 3) || m > u64::from(u32::MAX - 3) {
                    return Err(err(
                        line_no,
                        format!("N = {n}, M = {m}: too large for 32-bit indices"),
                    ));
                }
                if n > max_nodes {
                    return Err(err(
                        line_no,
                        format!(
                            "N = {n} nodes is above the limit of {max_nodes} (dimacs::read_limited)"
                        ),
                    ));
                }
                nodes = n as usize;
                declared_arcs = m as usize;
                have_p = true;
                // The header is not trusted with memory: reserve a little, grow as read.
                arcs.reserve(declared_arcs.min(1 << 16));
            }
            "n" => {
                if !have_p {
                    return Err(err(line_no, "'n' line before the 'p' line"));
                }
                let id = parse_id(toks.next(), line_no, nodes, "node id")? as usize;
                let slot = match toks.next() {
                    Some("s") => &mut source,
                    Some("t") => &mut sink,
                    other => {
                        return Err(err(
                            line_no,
                            format!("expected 's' or 't', found {other:?}"),
                        ));
                    }
                };
                if slot.replace(id).is_some() {
                    return Err(err(line_no, "terminal given twice"));
                }
            }
            "a" => {
                if !have_p {
                    return Err(err(line_no, "'a' line before the 'p' line"));
                }
                let u = parse_id(toks.next(), line_no, nodes, "arc tail")?;
                let v = parse_id(toks.next(), line_no, nodes, "arc head")?;
                let tok = toks
                    .next()
                    .ok_or_else(|| err(line_no, "missing capacity"))?;
                let cap: i64 = tok
                    .parse()
                    .map_err(|_| err(line_no, format!("capacity {tok:?} is not an integer")))?;
                if cap < 0 {
                    return Err(err(line_no, format!("negative capacity {cap}")));
                }
                arcs.push((u, v, cap));
            }
            other => return Err(err(line_no, format!("unknown line type {other:?}"))),
        }
        if toks.next().is_some() {
            return Err(err(line_no, "unexpected extra fields"));
        }
    }
    if !have_p {
        return Err(err(0, "no 'p max N M' line"));
    }
    let source = source.ok_or_else(|| err(0, "no source ('n ID s') line"))?;
    let sink = sink.ok_or_else(|| err(0, "no sink ('n ID t') line"))?;
    if source == sink {
        return Err(err(
            0,
            format!("the source and the sink are the same node {}", source + 1),
        ));
    }
    if arcs.len() != declared_arcs {
        return Err(err(
            0,
            format!(
                "'p' line declares {declared_arcs} arcs, the file has {}",
                arcs.len()
            ),
        ));
    }
    Ok(Problem {
        nodes,
        source,
        sink,
        arcs,
    })
}

/// Writes a problem in DIMACS form.
///
/// # Errors
/// [`Error::Dimacs`] (line 0) if writing fails.
pub fn write<W: Write>(problem: &Problem, mut w: W) -> Result<()> {
    let io = |e: std::io::Error| err(0, format!("cannot write: {e}"));
    writeln!(w, "p max {} {}", problem.nodes, problem.arcs.len()).map_err(io)?;
    writeln!(w, "n {} s", problem.source + 1).map_err(io)?;
    writeln!(w, "n {} t", problem.sink + 1).map_err(io)?;
    for &(u, v, c) in &problem.arcs {
        writeln!(w, "a {} {} {c}", u + 1, v + 1).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// A problem turned into a solvable graph: the graph, the graph node of every
/// non-terminal DIMACS node, and the constant flow of `s -> t` arcs.
#[derive(Debug, Clone)]
pub struct Built<G> {
    /// The graph (its flow plus `constant` is the problem's max flow).
    pub graph: G,
    /// For DIMACS node i (0-based), its graph node; `None` for the terminals.
    pub node_of: Vec<Option<NodeId>>,
    /// The capacity of arcs straight from the source to the sink.
    pub constant: i64,
}

impl<G> Built<G> {
    /// The cut as DESIGN.md's CUT file: one ASCII `0` (source side) or `1` (sink
    /// side) per DIMACS node, in id order, then a newline.
    pub fn cut_bytes<C: Capacity>(&self, problem: &Problem) -> Vec<u8>
    where
        G: MaxFlow<C>,
    {
        let mut out = Vec::with_capacity(self.node_of.len() + 1);
        for (i, n) in self.node_of.iter().enumerate() {
            let sink_side = match n {
                Some(n) => self.graph.segment(*n) == Some(Segment::Sink),
                None => i == problem.sink,
            };
            out.push(if sink_side { b'1' } else { b'0' });
        }
        out.push(b'\n');
        out
    }
}

/// Terminal capacities, paired edges and the constant, shared by both builders.
struct Reduced {
    /// Non-terminal DIMACS ids in order; their position is the graph node.
    inner: Vec<u32>,
    node_of: Vec<Option<NodeId>>,
    tlinks: Vec<(i64, i64)>,
    /// Paired edges `(u, v, cap u->v, cap v->u)` on graph nodes, `u < v`.
    edges: Vec<(u32, u32, i64, i64)>,
    constant: i64,
}

impl Reduced {
    /// The graph built from this reduction, with the node map and constant.
    fn with<G>(self, graph: G) -> Built<G> {
        Built {
            graph,
            node_of: self.node_of,
            constant: self.constant,
        }
    }
}

/// Checks what [`read`] guarantees of a problem, for one built by hand (its
/// fields are public): ids in range, distinct terminals, non-negative
/// capacities, counts within 32-bit indices.
fn check(p: &Problem) -> Result<()> {
    let limit = u64::from(u32::MAX - 3);
    for (what, count) in [("nodes", p.nodes), ("arcs", p.arcs.len())] {
        if count as u64 > limit {
            return Err(Error::TooLarge {
                what,
                count: count as u64,
                limit,
            });
        }
    }
    if p.source >= p.nodes || p.sink >= p.nodes || p.source == p.sink {
        return Err(err(
            0,
            format!(
                "the source ({}) and sink ({}) must be distinct nodes below N = {}",
                p.source, p.sink, p.nodes
            ),
        ));
    }
    let bad = p
        .arcs
        .iter()
        .enumerate()
        .find(|&(_, &(u, v, c))| u as usize >= p.nodes || v as usize >= p.nodes || c < 0);
    if let Some((k, &(u, v, c))) = bad {
        return Err(err(
            0,
            format!(
                "arc {k} ({u} -> {v}, capacity {c}): an id out of range or a negative capacity"
            ),
        ));
    }
    Ok(())
}

fn reduce(p: &Problem) -> Result<Reduced> {
    check(p)?;
    let overflow = || Error::Overflow {
        what: "the sum of parallel capacities",
        ty: "i64",
    };
    let mut node_of = vec![None; p.nodes];
    let mut inner = Vec::with_capacity(p.nodes.saturating_sub(2));
    for (i, slot) in node_of.iter_mut().enumerate() {
        if i != p.source && i != p.sink {
            *slot = Some(NodeId(inner.len() as u32));
            inner.push(i as u32);
        }
    }
    let mut tlinks = vec![(0i64, 0i64); inner.len()];
    let mut constant = 0i64;
    let (s, t) = (p.source as u32, p.sink as u32);
    for &(u, v, c) in &p.arcs {
        if u == v || v == s || u == t {
            continue;
        }
        if u == s && v == t {
            constant = constant.checked_add(c).ok_or_else(overflow)?;
        } else if u == s {
            let n = node_of[v as usize].expect("non-terminal").0 as usize;
            tlinks[n].0 = tlinks[n].0.checked_add(c).ok_or_else(overflow)?;
        } else if v == t {
            let n = node_of[u as usize].expect("non-terminal").0 as usize;
            tlinks[n].1 = tlinks[n].1.checked_add(c).ok_or_else(overflow)?;
        }
    }
    // Edges between graph nodes, grouped by their lower end `lo` (a counting
    // sort, two passes over the arcs) and ordered by `(hi, arc)` within a
    // group, so parallel arcs are adjacent and merged in file order. Sorting
    // all arcs by `(lo, hi)` instead, `grasp maxflow --solver grid` took
    // 0.25-0.30 s to build the 2.2 M-arc coffee 600 graph (0.18-0.19 s
    // now) and 1.24 s for the 9 M-arc 8-connected grid (0.54-0.70 s).
    let ends = |u: u32, v: u32| {
        let (a, b) = (
            node_of[u as usize].expect("inner").0,
            node_of[v as usize].expect("inner").0,
        );
        (a.min(b), a.max(b))
    };
    let between_nodes = |u: u32, v: u32| u != v && u != s && u != t && v != s && v != t;
    let mut start = vec![0u32; inner.len() + 1];
    for &(u, v, _) in &p.arcs {
        if between_nodes(u, v) {
            start[ends(u, v).0 as usize + 1] += 1;
        }
    }
    for n in 1..start.len() {
        start[n] += start[n - 1];
    }
    let mut grouped = vec![(0u32, 0u32); start[inner.len()] as usize];
    let mut fill = start.clone();
    for (k, &(u, v, _)) in p.arcs.iter().enumerate() {
        if between_nodes(u, v) {
            let (lo, hi) = ends(u, v);
            grouped[fill[lo as usize] as usize] = (hi, k as u32);
            fill[lo as usize] += 1;
        }
    }
    drop(fill);
    let mut edges: Vec<(u32, u32, i64, i64)> = Vec::new();
    for lo in 0..inner.len() {
        let group = &mut grouped[start[lo] as usize..start[lo + 1] as usize];
        group.sort_unstable();
        let lo = lo as u32;
        for &(hi, k) in group.iter() {
            let (u, _, c) = p.arcs[k as usize];
            let forward = node_of[u as usize].expect("inner").0 == lo;
            match edges.last_mut() {
                Some(e) if e.0 == lo && e.1 == hi => {
                    if forward {
                        e.2 = e.2.checked_add(c).ok_or_else(overflow)?;
                    } else {
                        e.3 = e.3.checked_add(c).ok_or_else(overflow)?;
                    }
                }
                _ => edges.push(if forward {
                    (lo, hi, c, 0)
                } else {
                    (lo, hi, 0, c)
                }),
            }
        }
    }
    Ok(Reduced {
        inner,
        node_of,
        tlinks,
        edges,
        constant,
    })
}

/// Converts a file capacity to `C`, or an overflow error.
fn to_cap<C: Capacity + TryFromI64>(c: i64) -> Result<C> {
    C::try_from_i64(c).ok_or(Error::Overflow {
        what: "a capacity of the file",
        ty: std::any::type_name::<C>(),
    })
}

/// Capacity types a DIMACS integer converts to.
pub trait TryFromI64: Sized {
    /// The value, or `None` if it does not fit.
    fn try_from_i64(v: i64) -> Option<Self>;
}
impl TryFromI64 for i32 {
    fn try_from_i64(v: i64) -> Option<Self> {
        i32::try_from(v).ok()
    }
}
impl TryFromI64 for i64 {
    fn try_from_i64(v: i64) -> Option<Self> {
        Some(v)
    }
}
impl TryFromI64 for f32 {
    fn try_from_i64(v: i64) -> Option<Self> {
        Some(v as f32)
    }
}
impl TryFromI64 for f64 {
    fn try_from_i64(v: i64) -> Option<Self> {
        Some(v as f64)
    }
}

/// Builds a general [`Graph`] from a problem.
///
/// # Errors
/// [`Error::Overflow`] if a capacity, or the sum of an edge's two capacities,
/// does not fit `C`. A problem built by hand, not by [`read`], may also give
/// [`Error::Dimacs`] (line 0) for an id out of range, the source equal to
/// the sink or a negative capacity, and [`Error::TooLarge`] for more nodes
/// or arcs than 32-bit indices hold.
pub fn to_graph<C: Capacity + TryFromI64>(p: &Problem) -> Result<Built<Graph<C>>> {
    let r = reduce(p)?;
    let graph = graph_of(&r)?;
    Ok(r.with(graph))
}

/// The general graph of a reduced problem.
fn graph_of<C: Capacity + TryFromI64>(r: &Reduced) -> Result<Graph<C>> {
    let mut g = Graph::with_capacity(r.inner.len(), r.edges.len());
    g.try_add_nodes(r.inner.len())?;
    for (i, &(cs, ct)) in r.tlinks.iter().enumerate() {
        if cs != 0 || ct != 0 {
            g.set_terminal_capacities(NodeId(i as u32), to_cap(cs)?, to_cap(ct)?)?;
        }
    }
    for &(u, v, c, rc) in &r.edges {
        g.add_edge(NodeId(u), NodeId(v), to_cap(c)?, to_cap(rc)?)?;
    }
    g.prepare();
    Ok(g)
}

/// Builds a [`GridGraph`] from a problem whose non-terminal nodes, in id order,
/// form a row-major 2-D grid (4- or 8-connected) or 3-D grid (6-connected): the
/// extents are found from the arcs' index offsets (1 and W; 1, W-1, W, W+1; or 1,
/// W, W*H) and every arc is checked to join grid neighbours. A graph that is
/// clearly no grid (more than 12 distinct id offsets among its first 65 536
/// arcs between nodes) is refused before it is reduced or allocated, so
/// trying this first costs little.
///
/// # Errors
/// [`Error::NotAGrid`] if the arcs do not form such a grid; the others as
/// [`to_graph`].
pub fn to_grid<C: Capacity + TryFromI64>(p: &Problem) -> Result<Built<GridGraph<C>>> {
    refuse_clear_non_grids(p)?;
    let r = reduce(p)?;
    let grid = grid_of(&r, grid_shape(&r)?)?;
    Ok(r.with(grid))
}

/// A problem built for the solver that suits it ([`to_best`]); boxed, as
/// both graphs are large values (a grid keeps its neighbour tables inline).
#[derive(Debug, Clone)]
pub enum Backend<C: Capacity> {
    /// The grid solver's graph.
    Grid(Box<Built<GridGraph<C>>>),
    /// The general graph.
    General(Box<Built<Graph<C>>>),
}

/// Builds a problem as a [`GridGraph`] if it is a grid ([`to_grid`]) that
/// the grid's padded layout stores in at most twice its nodes, else as a
/// general [`Graph`]: on a grid the grid solver is several times faster and
/// smaller, but a grid a few nodes wide (a path, a strip) is mostly padding
/// (1 x 10^6 nodes: 7x the general graph's memory, 5x its time, measured).
/// A grid too large for 32-bit arc indices (its padding counts) is tried as
/// a general graph too. The problem is reduced once either way.
///
/// # Errors
/// As [`to_graph`].
pub fn to_best<C: Capacity + TryFromI64>(p: &Problem) -> Result<Backend<C>> {
    let clear_non_grid = refuse_clear_non_grids(p).is_err();
    let r = reduce(p)?;
    if !clear_non_grid
        && let Ok(shape) = grid_shape(&r)
        && shape.compact()
    {
        match grid_of(&r, shape) {
            Err(Error::NotAGrid { .. } | Error::TooLarge { .. }) => {}
            grid => {
                let grid = grid?;
                return Ok(Backend::Grid(Box::new(r.with(grid))));
            }
        }
    }
    let graph = graph_of(&r)?;
    Ok(Backend::General(Box::new(r.with(graph))))
}

/// Reducing a problem costs a pass over it and the whole graph's memory;
/// most graphs that are no grid show it in their first arcs. A grid's arcs
/// between nodes have at most 4 index offsets, and in the file's ids each
/// can be 1 or 2 more (a terminal's id between the ends): so at most 12.
/// Only the first [`CLEAR_NON_GRID_ARCS`] arcs between nodes are looked at
/// (this is a shortcut; the grid check proper is [`grid_shape`]'s).
fn refuse_clear_non_grids(p: &Problem) -> Result<()> {
    let (s, t) = (p.source as u32, p.sink as u32);
    let between = p
        .arcs
        .iter()
        .filter(|&&(u, v, _)| u != v && u != s && u != t && v != s && v != t);
    let mut raw: Vec<u32> = Vec::new();
    for &(u, v, _) in between.take(CLEAR_NON_GRID_ARCS) {
        let o = u.abs_diff(v);
        if !raw.contains(&o) {
            raw.push(o);
            if raw.len() > 12 {
                return Err(Error::NotAGrid {
                    reason: format!(
                        "its arcs between nodes have more than 12 distinct id offsets ({raw:?}); a grid's have at most 4"
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The arcs between nodes [`refuse_clear_non_grids`] looks at. Looking at
/// all of them, the 13.5 M-arc coffee 1500 graph took 0.594-0.615 s to build
/// (`grasp maxflow`, three runs), against 0.567-0.585 s with this limit.
const CLEAR_NON_GRID_ARCS: usize = 1 << 16;

/// A grid's connectivity and extents, as found from its arcs.
#[derive(Debug, Clone, Copy)]
struct GridShape {
    conn: GridConnectivity,
    w: u32,
    h: u32,
    d: u32,
}

impl GridShape {
    /// Whether the grid's padded layout stores at most twice its nodes.
    fn compact(self) -> bool {
        let (pw, ph, pd) = padded_extents(self.w, self.h, self.d, self.conn);
        pw * ph * pd <= 2 * u64::from(self.w) * u64::from(self.h) * u64::from(self.d)
    }
}

/// The grid a reduced problem's arcs describe, from their index offsets.
fn grid_shape(r: &Reduced) -> Result<GridShape> {
    let not_grid = |reason: String| Error::NotAGrid { reason };
    let n = r.inner.len() as u64;
    let mut offsets: Vec<u64> = Vec::new();
    for &(u, v, _, _) in &r.edges {
        let o = u64::from(v - u);
        if !offsets.contains(&o) {
            offsets.push(o);
            if offsets.len() > 4 {
                return Err(not_grid(format!(
                    "more than 4 distinct index offsets ({offsets:?})"
                )));
            }
        }
    }
    offsets.sort_unstable();
    let (conn, w, h, d) = match offsets.as_slice() {
        [] => (GridConnectivity::Four, n.max(1), 1, 1),
        [1] => (GridConnectivity::Four, n, 1, 1),
        [1, w] => (GridConnectivity::Four, *w, n / w, 1),
        [1, a, b, c] if *b == a + 1 && *c == b + 1 => (GridConnectivity::Eight, *b, n / b, 1),
        [1, w, wh] if wh % w == 0 => (GridConnectivity::Six, *w, wh / w, n / wh),
        other => {
            return Err(not_grid(format!(
                "index offsets {other:?} fit no 4-, 8- or 6-connected grid"
            )));
        }
    };
    if w * h * d != n || n == 0 {
        return Err(not_grid(format!(
            "{n} nodes do not fill a {w}x{h}x{d} grid"
        )));
    }
    let too_big = |_| not_grid(format!("grid {w}x{h}x{d} too large"));
    Ok(GridShape {
        conn,
        w: u32::try_from(w).map_err(too_big)?,
        h: u32::try_from(h).map_err(too_big)?,
        d: u32::try_from(d).map_err(too_big)?,
    })
}

/// The grid graph of a reduced problem of that shape; [`Error::NotAGrid`]
/// if an arc joins no grid neighbours.
fn grid_of<C: Capacity + TryFromI64>(r: &Reduced, shape: GridShape) -> Result<GridGraph<C>> {
    let GridShape { conn, w, h, d } = shape;
    let mut g = if conn == GridConnectivity::Six {
        GridGraph::new_3d(w, h, d)?
    } else {
        GridGraph::new_2d(w, h, conn)?
    };
    for (i, &(cs, ct)) in r.tlinks.iter().enumerate() {
        if cs != 0 || ct != 0 {
            g.set_terminal_capacities(NodeId(i as u32), to_cap(cs)?, to_cap(ct)?)?;
        }
    }
    // Each edge joins `u` to `u + offset` (`u < v`): the direction is the
    // one with that offset. The edges come sorted by `u`, so its coordinates
    // are counted up, not divided out.
    let (wi, hi) = (i64::from(w), i64::from(h));
    let dirs: Vec<(u64, usize)> = (conn.directions().iter().enumerate())
        .filter_map(|(k, &(dx, dy, dz))| {
            let o = dx + dy * wi + dz * wi * hi;
            (o > 0).then_some((o as u64, k))
        })
        .collect();
    let (mut at, mut node) = ((0, 0, 0), 0u32);
    for &(u, v, c, rc) in &r.edges {
        debug_assert!(u >= node, "edges sorted by their lower end");
        while node < u {
            node += 1;
            at.0 += 1;
            if at.0 == w {
                at = (0, at.1 + 1, at.2);
                if at.1 == h {
                    at = (0, 0, at.2 + 1);
                }
            }
        }
        let no_neighbours = || Error::NotAGrid {
            reason: format!(
                "arc between nodes {} and {} joins no grid neighbours",
                r.inner[u as usize] + 1,
                r.inner[v as usize] + 1
            ),
        };
        let offset = u64::from(v - u);
        let &(_, dir) = dirs
            .iter()
            .find(|&&(o, _)| o == offset)
            .ok_or_else(no_neighbours)?;
        match g.set_neighbor_capacities_at(NodeId(u), at, dir, to_cap(c)?, to_cap(rc)?) {
            Err(Error::OutsideGrid { .. }) => return Err(no_neighbours()),
            other => other?,
        }
    }
    Ok(g)
}

/// What [`update_graph`] and [`update_grid`] changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Changes {
    /// Nodes whose terminal capacities changed.
    pub terminals: usize,
    /// Edges whose capacities changed.
    pub edges: usize,
}

fn same_topology(built_nodes: usize, r: &Reduced, edges: usize) -> Result<()> {
    if built_nodes != r.inner.len() || edges != r.edges.len() {
        return Err(Error::Dimacs {
            line: 0,
            message: format!(
                "the new problem has {} nodes and {} edges, the graph {built_nodes} and {edges}",
                r.inner.len(),
                r.edges.len()
            ),
        });
    }
    Ok(())
}

fn update_terminals<C, G>(g: &mut G, r: &Reduced) -> Result<usize>
where
    C: Capacity + TryFromI64,
    G: MaxFlow<C>,
{
    let mut changed = 0;
    for (i, &(cs, ct)) in r.tlinks.iter().enumerate() {
        let node = NodeId(i as u32);
        let new = (to_cap::<C>(cs)?, to_cap::<C>(ct)?);
        if g.terminal_capacities(node)? != new {
            g.set_terminal_capacities(node, new.0, new.1)?;
            changed += 1;
        }
    }
    Ok(changed)
}

/// Gives a built general graph the capacities of another problem with the same
/// nodes and edges (for instance the next GrabCut iteration), so that the next
/// solve continues from the current flow and trees.
///
/// # Errors
/// [`Error::Dimacs`] (line 0) if the topology differs; the others as
/// [`to_graph`].
pub fn update_graph<C: Capacity + TryFromI64>(
    built: &mut Built<Graph<C>>,
    p: &Problem,
) -> Result<Changes> {
    let r = reduce(p)?;
    same_topology(built.graph.node_count(), &r, built.graph.edge_count())?;
    let mut changes = Changes {
        terminals: update_terminals(&mut built.graph, &r)?,
        edges: 0,
    };
    for (e, &(u, v, c, rc)) in r.edges.iter().enumerate() {
        let id = super::EdgeId(e as u32);
        if built.graph.edge_endpoints(id)? != (NodeId(u), NodeId(v)) {
            return Err(Error::Dimacs {
                line: 0,
                message: format!("edge {e} joins other nodes in the new problem"),
            });
        }
        let new = (to_cap::<C>(c)?, to_cap::<C>(rc)?);
        if built.graph.edge_capacities(id)? != new {
            built.graph.set_edge_capacities(id, new.0, new.1)?;
            changes.edges += 1;
        }
    }
    built.constant = r.constant;
    Ok(changes)
}

/// [`update_graph`] for a grid built by [`to_grid`].
///
/// # Errors
/// As [`update_graph`], and [`Error::NotAGrid`] if an edge is not a grid edge.
pub fn update_grid<C: Capacity + TryFromI64>(
    built: &mut Built<GridGraph<C>>,
    p: &Problem,
) -> Result<Changes> {
    let r = reduce(p)?;
    let g = &mut built.graph;
    if g.node_count() != r.inner.len() {
        return Err(Error::Dimacs {
            line: 0,
            message: "the new problem has another node count".into(),
        });
    }
    let mut changes = Changes {
        terminals: update_terminals(g, &r)?,
        edges: 0,
    };
    let (w, h, _) = g.dimensions();
    let dirs = g.connectivity().directions();
    for &(u, v, c, rc) in &r.edges {
        let dir = grid_direction(dirs, u64::from(w), u64::from(h), u, v).ok_or_else(|| {
            Error::NotAGrid {
                reason: format!("nodes {u} and {v} are not grid neighbours"),
            }
        })?;
        let new = (to_cap::<C>(c)?, to_cap::<C>(rc)?);
        if g.neighbor_capacities(NodeId(u), dir)? != new {
            g.set_neighbor_capacities(NodeId(u), dir, new.0, new.1)?;
            changes.edges += 1;
        }
    }
    built.constant = r.constant;
    Ok(changes)
}

/// The direction from grid node `u` to grid node `v`, if they are neighbours.
fn grid_direction(dirs: &[(i64, i64, i64)], w: u64, h: u64, u: u32, v: u32) -> Option<usize> {
    let (u, v) = (u64::from(u), u64::from(v));
    let (ux, uy, uz) = (u % w, (u / w) % h, u / (w * h));
    let (vx, vy, vz) = (v % w, (v / w) % h, v / (w * h));
    let step = (
        vx as i64 - ux as i64,
        vy as i64 - uy as i64,
        vz as i64 - uz as i64,
    );
    dirs.iter().position(|&s| s == step)
}
