//! The general-graph solver: any nodes, any edges.
//!
//! Layout (after Jensen et al.'s MBK-R): 32-bit indices; arcs stored per tail node
//! contiguously (CSR), built on the first solve; each arc holds its head, its
//! sister and its residual. With i32 capacities that is 12 bytes an arc, plus 2 for
//! the edge-to-arc map and 4 for the edge's original capacities (so an edge can
//! later be set to new absolute capacities): 18 against BK 3.04's 32. A node takes
//! 16 bytes of search state, 4 for its first arc and 8 for its original terminal
//! capacities (28 with i32), against BK's 48.

use super::capacity::Capacity;
use super::core::{Core, MAX_INDEX, Topology};
use super::{EdgeId, MaxFlow, NodeId, Segment, check_edge_pair};
use crate::error::{Error, Result};

#[derive(Debug, Clone, Default)]
struct Csr {
    /// Arcs of node i: `first[i]..first[i + 1]`.
    first: Vec<u32>,
    head: Vec<u32>,
    sister: Vec<u32>,
}

impl Topology for Csr {
    #[inline]
    fn arcs(&self, i: u32) -> std::ops::Range<u32> {
        self.first[i as usize]..self.first[i as usize + 1]
    }
    #[inline]
    fn head(&self, a: u32) -> u32 {
        self.head[a as usize]
    }
    #[inline]
    fn sister(&self, a: u32) -> u32 {
        self.sister[a as usize]
    }
}

/// A max-flow graph with explicit edges, solved by Boykov-Kolmogorov.
///
/// ```
/// use grabcut::maxflow::{Graph, MaxFlow, Segment};
/// let mut g = Graph::<i32>::new();
/// let a = g.add_node();
/// let b = g.add_node();
/// g.set_terminal_capacities(a, 5, 0)?; // source -> a: 5
/// g.set_terminal_capacities(b, 0, 4)?; // b -> sink: 4
/// g.add_edge(a, b, 3, 0)?;             // a -> b: 3
/// assert_eq!(g.maxflow()?, 3);
/// assert_eq!(g.segment(a), Some(Segment::Source));
/// assert_eq!(g.segment(b), Some(Segment::Sink));
/// // Change a capacity and solve again from the previous flow and trees.
/// g.set_terminal_capacities(a, 1, 0)?;
/// assert_eq!(g.maxflow()?, 1);
/// # Ok::<(), grabcut::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Graph<C: Capacity> {
    core: Core<C>,
    csr: Csr,
    /// Original terminal capacities (source, sink) of each node.
    terminals: Vec<(C, C)>,
    /// Original capacities `(u -> v, v -> u)` of every edge.
    original: Vec<(C, C)>,
    /// Endpoints of the edges not laid out yet (`built_edges..`).
    pending: Vec<(u32, u32)>,
    /// Arc of each built edge's u -> v direction.
    edge_arc: Vec<u32>,
    /// Edges `..built_edges` are in the CSR arrays.
    built_edges: usize,
}

impl<C: Capacity> Default for Graph<C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<C: Capacity> Graph<C> {
    /// An empty graph.
    #[must_use]
    pub fn new() -> Self {
        Self::with_capacity(0, 0)
    }

    /// An empty graph with room for `nodes` nodes and `edges` edges.
    #[must_use]
    pub fn with_capacity(nodes: usize, edges: usize) -> Self {
        let mut core = Core::new(0, 0);
        core.nodes.reserve(nodes);
        Self {
            core,
            csr: Csr::default(),
            terminals: Vec::with_capacity(nodes),
            original: Vec::with_capacity(edges),
            pending: Vec::with_capacity(edges),
            edge_arc: Vec::new(),
            built_edges: 0,
        }
    }

    /// Adds one node, with no terminal capacity.
    ///
    /// # Panics
    /// If the graph already has `u32::MAX - 3` nodes (see [`Graph::try_add_nodes`]).
    pub fn add_node(&mut self) -> NodeId {
        self.try_add_nodes(1)
            .expect("node count exceeds 32-bit indices")
    }

    /// Adds `n` nodes; returns the first one's id (they are consecutive).
    ///
    /// # Errors
    /// [`Error::TooLarge`] if the total would exceed 32-bit indices.
    pub fn try_add_nodes(&mut self, n: usize) -> Result<NodeId> {
        let first = self.core.nodes();
        let total = first as u64 + n as u64;
        if total > MAX_INDEX {
            return Err(Error::TooLarge {
                what: "nodes",
                count: total,
                limit: MAX_INDEX,
            });
        }
        for _ in 0..n {
            self.core.push_node();
            self.terminals.push((C::ZERO, C::ZERO));
        }
        Ok(NodeId(first as u32))
    }

    /// The number of edges.
    #[must_use]
    pub fn edge_count(&self) -> usize {
        self.original.len()
    }

    fn check_node(&self, node: NodeId) -> Result<u32> {
        if (node.0 as usize) < self.core.nodes() {
            Ok(node.0)
        } else {
            Err(Error::NodeOutOfRange {
                node: u64::from(node.0),
                nodes: self.core.nodes() as u64,
            })
        }
    }

    /// Adds an edge with capacity `cap` from `u` to `v` and `rev_cap` from `v` to `u`.
    ///
    /// Edges may be added after a solve; the next solve then starts its trees
    /// afresh (the flow found so far is kept).
    ///
    /// # Errors
    /// [`Error::NodeOutOfRange`], [`Error::SelfLoop`], [`Error::InvalidCapacity`]
    /// for a negative or non-finite capacity, [`Error::Overflow`] if
    /// `cap + rev_cap` does not fit `C` (the residuals of an edge always add up to
    /// it), [`Error::TooLarge`] past 32-bit arc indices.
    pub fn add_edge(&mut self, u: NodeId, v: NodeId, cap: C, rev_cap: C) -> Result<EdgeId> {
        let (u, v) = (self.check_node(u)?, self.check_node(v)?);
        if u == v {
            return Err(Error::SelfLoop { node: u64::from(u) });
        }
        check_edge_pair(cap, rev_cap, "an edge")?;
        let arcs = 2 * (self.original.len() as u64 + 1);
        if arcs > MAX_INDEX {
            return Err(Error::TooLarge {
                what: "arcs",
                count: arcs,
                limit: MAX_INDEX,
            });
        }
        self.original.push((cap, rev_cap));
        self.pending.push((u, v));
        Ok(EdgeId(self.original.len() as u32 - 1))
    }

    /// Lays the arcs out for solving (per-node contiguous arrays). The first solve
    /// does this itself; call it beforehand to keep the layout work out of a timed
    /// solve. Edges added later are merged in by the next solve.
    pub fn prepare(&mut self) {
        self.build();
    }

    /// Builds (or rebuilds) the CSR arrays from the edges, keeping the residuals of
    /// edges already built.
    fn build(&mut self) {
        if self.pending.is_empty() && !self.csr.first.is_empty() {
            return;
        }
        let n = self.core.nodes();
        let m = self.original.len();
        // Endpoints and residuals of every edge in edge order: built ones from the
        // old arrays, new ones from their capacities.
        let mut ends: Vec<(u32, u32)> = Vec::with_capacity(m);
        let mut res: Vec<(C, C)> = Vec::with_capacity(m);
        for &a in &self.edge_arc {
            let s = self.csr.sister[a as usize];
            ends.push((self.csr.head[s as usize], self.csr.head[a as usize]));
            res.push((self.core.rcap[a as usize], self.core.rcap[s as usize]));
        }
        ends.append(&mut self.pending);
        self.pending = Vec::new();
        res.extend_from_slice(&self.original[self.built_edges..]);
        // Free the old arrays before allocating the new ones.
        self.csr = Csr::default();
        self.core.rcap = Vec::new();
        self.edge_arc = Vec::new();
        let mut first = vec![0u32; n + 1];
        for &(u, v) in &ends {
            first[u as usize + 1] += 1;
            first[v as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        let mut fill = first.clone();
        let mut head = vec![0u32; 2 * m];
        let mut sister = vec![0u32; 2 * m];
        let mut rcap = vec![C::ZERO; 2 * m];
        let mut edge_arc = vec![0u32; m];
        for (e, &(u, v)) in ends.iter().enumerate() {
            let a = fill[u as usize];
            fill[u as usize] += 1;
            let b = fill[v as usize];
            fill[v as usize] += 1;
            head[a as usize] = v;
            head[b as usize] = u;
            sister[a as usize] = b;
            sister[b as usize] = a;
            rcap[a as usize] = res[e].0;
            rcap[b as usize] = res[e].1;
            edge_arc[e] = a;
        }
        self.csr = Csr {
            first,
            head,
            sister,
        };
        self.core.rcap = rcap;
        self.edge_arc = edge_arc;
        self.built_edges = m;
        // Arc indices changed: the next solve must grow its trees anew.
        self.core.solves = 0;
    }

    /// Sets an edge's capacities anew (both directions). Before a solve this just
    /// replaces them; after one, the flow is kept where it still fits and the
    /// difference moved to the terminals (Kohli & Torr), so the next solve
    /// continues from it.
    ///
    /// # Errors
    /// [`Error::EdgeOutOfRange`], [`Error::InvalidCapacity`], [`Error::Overflow`].
    pub fn set_edge_capacities(&mut self, edge: EdgeId, cap: C, rev_cap: C) -> Result<()> {
        let e = self.check_edge(edge)?;
        check_edge_pair(cap, rev_cap, "an edge")?;
        let (c0, r0) = self.original[e];
        if e < self.built_edges {
            let a = self.edge_arc[e];
            self.core
                .add_arc_capacity(&self.csr, a, cap.sub(c0), rev_cap.sub(r0))?;
        }
        self.original[e] = (cap, rev_cap);
        Ok(())
    }

    /// An edge's residual capacities `(u -> v, v -> u)` after the last solve (its
    /// capacities before any).
    ///
    /// # Errors
    /// [`Error::EdgeOutOfRange`].
    pub fn edge_residuals(&self, edge: EdgeId) -> Result<(C, C)> {
        let e = self.check_edge(edge)?;
        if e < self.built_edges {
            let a = self.edge_arc[e] as usize;
            Ok((
                self.core.rcap[a],
                self.core.rcap[self.csr.sister[a] as usize],
            ))
        } else {
            Ok(self.original[e])
        }
    }

    /// An edge's capacities as last set.
    ///
    /// # Errors
    /// [`Error::EdgeOutOfRange`].
    pub fn edge_capacities(&self, edge: EdgeId) -> Result<(C, C)> {
        Ok(self.original[self.check_edge(edge)?])
    }

    /// An edge's endpoints `(u, v)`.
    ///
    /// # Errors
    /// [`Error::EdgeOutOfRange`].
    pub fn edge_endpoints(&self, edge: EdgeId) -> Result<(NodeId, NodeId)> {
        let e = self.check_edge(edge)?;
        if e < self.built_edges {
            let a = self.edge_arc[e] as usize;
            let s = self.csr.sister[a] as usize;
            Ok((NodeId(self.csr.head[s]), NodeId(self.csr.head[a])))
        } else {
            let (u, v) = self.pending[e - self.built_edges];
            Ok((NodeId(u), NodeId(v)))
        }
    }

    fn check_edge(&self, edge: EdgeId) -> Result<usize> {
        let e = edge.0 as usize;
        if e < self.original.len() {
            Ok(e)
        } else {
            Err(Error::EdgeOutOfRange {
                edge: u64::from(edge.0),
                edges: self.original.len() as u64,
            })
        }
    }

    /// Solves by push-relabel instead of BK, from the current flow; returns
    /// the maximum flow, and leaves the graph as [`MaxFlow::maxflow`] would:
    /// the same flow value and cut, residuals of a maximum flow, search trees
    /// from which a later [`MaxFlow::maxflow`] continues after capacity
    /// changes.
    ///
    /// Use it where BK is slow: graphs whose flow travels far through narrow
    /// passages, such as Goldberg's GENRMF frames or random sparse graphs (a
    /// 32 x 32 x 64 GENRMF graph of 65 k nodes: 3.8 s by our BK, 0.15 s by
    /// this, in two benchmark runs one after the other).
    /// On vision graphs (grids, GrabCut) BK is the faster one.
    ///
    /// Push-relabel's first phase ends with a maximum preflow: the flow
    /// value is known, but some nodes that cannot reach the sink hold flow
    /// they could not pass on. Its second phase returns that excess to the
    /// source links it came from; here BK does it, on the residual graph,
    /// with the excesses as sources and the source links' flows as sinks (the
    /// flow's paths, reversed, carry it all back). BK then grows its trees on
    /// the flow (finding no path), so that the cut and any later solve are
    /// its own.
    ///
    /// ```
    /// use grabcut::maxflow::{Graph, MaxFlow, Segment};
    /// let mut g = Graph::<i32>::new();
    /// let (a, b, c) = (g.add_node(), g.add_node(), g.add_node());
    /// g.set_terminal_capacities(a, 9, 0)?;
    /// g.set_terminal_capacities(c, 0, 9)?;
    /// g.add_edge(a, b, 4, 0)?;
    /// g.add_edge(b, c, 3, 0)?;
    /// assert_eq!(g.maxflow_push_relabel()?, 3);
    /// assert_eq!(g.segment(b), Some(Segment::Source));
    /// assert_eq!(g.segment(c), Some(Segment::Sink));
    /// // Later solves reuse this flow, as after any solve.
    /// g.add_edge(a, c, 2, 0)?;
    /// assert_eq!(g.maxflow()?, 5);
    /// # Ok::<(), grabcut::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Overflow`] if a node could hold more excess than `C` holds
    /// (its source residual plus the residuals into it), or the flow could
    /// outgrow `C::Flow` (the flow so far plus every source residual): both
    /// are checked before anything changes, so the graph is left as it was.
    pub fn maxflow_push_relabel(&mut self) -> Result<C::Flow> {
        self.build();
        let n = self.core.nodes() as u32;
        let mut tr: Vec<C> = (0..n).map(|i| self.core.tr(i)).collect();
        self.check_push_relabel_bounds(&tr)?;
        // The flow phase one sends down each source link: all of it.
        let sent: Vec<C> = tr
            .iter()
            .map(|&t| if t > C::ZERO { t } else { C::ZERO })
            .collect();
        let (pushed, excess) =
            super::pushrelabel::max_preflow(&self.csr, &mut tr, &mut self.core.rcap)?;
        let flow = self.core.flow;
        if excess.iter().any(|&e| e > C::ZERO_FLOW) {
            // Phase two by BK: each node's excess as source residual, the
            // flow its own source link carries as sink residual (in one
            // signed residual, the node first takes back what it can
            // itself). The bounds checked above make every excess fit `C`.
            for (i, (&e, &f)) in excess.iter().zip(&sent).enumerate() {
                let e = C::from_flow(e).filter(|&e| e > C::ZERO).unwrap_or(C::ZERO);
                self.core.nodes[i].tr = e.sub(f);
            }
            self.core.solve(&self.csr, false)?;
            // What each source link took back is its flow plus what is left
            // of its sink residual; nodes without one keep phase one's.
            for (t, (i, &f)) in tr.iter_mut().zip(sent.iter().enumerate()) {
                let left = self.core.tr(i as u32);
                debug_assert!(left <= C::ZERO, "excess left after phase two");
                if f > C::ZERO {
                    *t = f.add(left);
                }
            }
        }
        for (i, &t) in tr.iter().enumerate() {
            self.core.nodes[i].tr = t;
        }
        self.core.flow = C::flow_sum(flow, pushed).ok_or(Error::Overflow {
            what: "the flow",
            ty: std::any::type_name::<C::Flow>(),
        })?;
        self.core.solve(&self.csr, false)
    }

    /// The bounds under which [`Graph::maxflow_push_relabel`] cannot
    /// overflow: each node's source residual plus the residuals into it fit
    /// `C` (no excess is larger), and the flow plus every source residual
    /// fits `C::Flow` (phase one sends at most that).
    fn check_push_relabel_bounds(&self, tr: &[C]) -> Result<()> {
        let overflow = |ty| Error::Overflow {
            what: "push-relabel's excess or flow",
            ty,
        };
        let mut total = self.core.flow;
        for (v, &t) in (0u32..).zip(tr) {
            let source = if t > C::ZERO { t } else { C::ZERO };
            let mut bound = source.to_flow();
            for a in self.csr.arcs(v) {
                let into = self.core.rcap[self.csr.sister(a) as usize];
                bound = C::flow_add(bound, into)
                    .ok_or_else(|| overflow(std::any::type_name::<C::Flow>()))?;
            }
            C::from_flow(bound).ok_or_else(|| overflow(std::any::type_name::<C>()))?;
            total = C::flow_add(total, source)
                .ok_or_else(|| overflow(std::any::type_name::<C::Flow>()))?;
        }
        Ok(())
    }

    /// Bytes of heap memory the graph holds now.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.core.heap_bytes()
            + (self.csr.first.capacity() + self.csr.head.capacity() + self.csr.sister.capacity())
                * 4
            + (self.terminals.capacity() + self.original.capacity()) * 2 * std::mem::size_of::<C>()
            + self.pending.capacity() * 8
            + self.edge_arc.capacity() * 4
    }
}

impl<C: Capacity> MaxFlow<C> for Graph<C> {
    fn node_count(&self) -> usize {
        self.core.nodes()
    }

    fn set_terminal_capacities(&mut self, node: NodeId, source: C, sink: C) -> Result<()> {
        let i = self.check_node(node)?;
        self.core
            .set_terminals(i, &mut self.terminals[i as usize], source, sink)
    }

    fn terminal_capacities(&self, node: NodeId) -> Result<(C, C)> {
        let i = self.check_node(node)?;
        Ok(self.terminals[i as usize])
    }

    fn terminal_residuals(&self, node: NodeId) -> Result<(C, C)> {
        let i = self.check_node(node)?;
        Ok(super::split_residual(self.core.tr(i)))
    }

    fn maxflow(&mut self) -> Result<C::Flow> {
        self.build();
        self.core.solve(&self.csr, true)
    }

    fn maxflow_fresh(&mut self) -> Result<C::Flow> {
        self.build();
        self.core.solve(&self.csr, false)
    }

    fn flow(&self) -> C::Flow {
        self.core.flow
    }

    fn segment(&self, node: NodeId) -> Option<Segment> {
        let i = self.check_node(node).ok()?;
        Some(if self.core.in_sink(i) {
            Segment::Sink
        } else {
            Segment::Source
        })
    }
}
