//! Max-flow / min-cut by Boykov & Kolmogorov's algorithm, on general graphs
//! ([`Graph`]) and on implicit 2-D and 3-D grids ([`GridGraph`]), behind one
//! trait ([`MaxFlow`]).
//!
//! This module uses no image type: it is a min-cut library of its own.
//!
//! * Capacities are `i32`, `i64`, `f32` or `f64` ([`Capacity`]). Integer graphs
//!   check every sum that can grow, so an overflow is an [`Error::Overflow`],
//!   never a wrapped flow.
//! * Terminal links are capacities per node ([`MaxFlow::set_terminal_capacities`]),
//!   kept as one signed residual as in BK's `add_tweights`; edges carry a capacity
//!   each way.
//! * After a solve, capacities may be changed and the graph solved again: the
//!   previous flow is kept and the search trees repaired around the changed nodes
//!   (Kohli & Torr's dynamic graph cuts; BK's `reuse_trees` + `mark_node`, done
//!   for you: every change marks the nodes it touches).
//! * Before growing its trees, a solve pushes the shortest augmenting paths
//!   directly, source -> i -> j -> sink and source -> i -> j -> k -> sink
//!   through a free `j` (a reused solve: among the changed nodes only):
//!   BK would find each by growing trees, and then repair the trees its
//!   saturation breaks.
//! * For graphs unlike vision's, where flow travels far through narrow
//!   passages (GENRMF frames, random sparse graphs), BK's adoptions degrade;
//!   [`Graph::maxflow_push_relabel`] solves those by push-relabel and leaves
//!   the same state a BK solve would (so reuse works after it too).
//! * The cut: [`MaxFlow::segment`] gives each node's side. Nodes that neither tree
//!   reached are on the source side (as BK's default).
//!
//! ```
//! use grabcut::maxflow::{GridGraph, GridConnectivity, MaxFlow, NodeId, Segment};
//! // A 3x1 grid: the left pixel wants the source, the right one the sink.
//! let mut g = GridGraph::<i32>::new_2d(3, 1, GridConnectivity::Four)?;
//! g.set_terminal_capacities(NodeId::new(0), 10, 0)?;
//! g.set_terminal_capacities(NodeId::new(2), 0, 10)?;
//! for x in 0..2 {
//!     // Direction 0 is +x; an edge of capacity 1 each way.
//!     g.set_neighbor_capacities(NodeId::new(x), 0, 1, 1)?;
//! }
//! assert_eq!(g.maxflow()?, 1);
//! assert_eq!(g.segment(NodeId::new(0)), Some(Segment::Source));
//! assert_eq!(g.segment(NodeId::new(2)), Some(Segment::Sink));
//! # Ok::<(), grabcut::Error>(())
//! ```

mod capacity;
mod core;
pub mod dimacs;
mod graph;
mod grid;
mod pushrelabel;

pub use capacity::Capacity;
pub use graph::Graph;
pub use grid::{GridConnectivity, GridGraph};

use crate::error::{Error, Result};

/// A node of a graph (a u32 index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub(crate) u32);

impl NodeId {
    /// The node with this index (for grids: `x + width * (y + height * z)`).
    #[must_use]
    pub const fn new(index: u32) -> Self {
        Self(index)
    }

    /// The index.
    #[must_use]
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

/// An edge of a [`Graph`] (a u32 index, in the order edges were added).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeId(pub(crate) u32);

impl EdgeId {
    /// The edge with this index.
    #[must_use]
    pub const fn new(index: u32) -> Self {
        Self(index)
    }

    /// The index.
    #[must_use]
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

/// The side of the minimum cut a node is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Segment {
    /// With the source.
    Source,
    /// With the sink.
    Sink,
}

/// What every max-flow backend offers: terminal capacities, a solve that reuses
/// the previous one, and the cut.
pub trait MaxFlow<C: Capacity> {
    /// The number of nodes.
    fn node_count(&self) -> usize;

    /// Sets a node's terminal capacities: `source` on the link source -> node,
    /// `sink` on node -> sink. After a solve the flow is kept where it fits, and
    /// the next [`maxflow`](MaxFlow::maxflow) continues from it.
    ///
    /// # Errors
    /// [`Error::NodeOutOfRange`], [`Error::InvalidCapacity`] (negative or not
    /// finite), [`Error::Overflow`].
    fn set_terminal_capacities(&mut self, node: NodeId, source: C, sink: C) -> Result<()>;

    /// A node's terminal capacities as last set.
    ///
    /// # Errors
    /// [`Error::NodeOutOfRange`].
    fn terminal_capacities(&self, node: NodeId) -> Result<(C, C)>;

    /// A node's residual terminal capacities `(source -> node, node -> sink)`;
    /// at most one is non-zero (the common part is flow).
    ///
    /// # Errors
    /// [`Error::NodeOutOfRange`].
    fn terminal_residuals(&self, node: NodeId) -> Result<(C, C)>;

    /// Solves, reusing the previous solve's flow and search trees when there is
    /// one; returns the maximum flow (= the minimum cut's capacity).
    ///
    /// # Errors
    /// [`Error::Overflow`] if the flow does not fit the flow type.
    fn maxflow(&mut self) -> Result<C::Flow>;

    /// Solves keeping the previous flow but growing the search trees anew (BK
    /// without `reuse_trees`); gives the same flow and cut as [`MaxFlow::maxflow`].
    ///
    /// # Errors
    /// As [`MaxFlow::maxflow`].
    fn maxflow_fresh(&mut self) -> Result<C::Flow>;

    /// The flow found by the last solve.
    fn flow(&self) -> C::Flow;

    /// The side of the cut `node` is on after the last solve; `None` if there is no
    /// such node.
    fn segment(&self, node: NodeId) -> Option<Segment>;
}

/// Rejects negative and non-finite capacities.
pub(crate) fn check_capacity<C: Capacity>(c: C, what: &'static str) -> Result<()> {
    if c.is_valid() && c >= C::ZERO {
        Ok(())
    } else {
        Err(Error::InvalidCapacity {
            what,
            value: c.as_f64(),
        })
    }
}

/// Checks an edge's two capacities: each valid, and their sum (which the
/// residuals of the pair always add up to) within `C`.
pub(crate) fn check_edge_pair<C: Capacity>(cap: C, rev_cap: C, what: &'static str) -> Result<()> {
    check_capacity(cap, what)?;
    check_capacity(rev_cap, what)?;
    cap.checked_add(rev_cap).map(|_| ()).ok_or(Error::Overflow {
        what: "an edge's two capacities",
        ty: std::any::type_name::<C>(),
    })
}

/// A signed terminal residual as `(source -> node, node -> sink)`.
pub(crate) fn split_residual<C: Capacity>(tr: C) -> (C, C) {
    if tr > C::ZERO {
        (tr, C::ZERO)
    } else {
        (C::ZERO, tr.neg())
    }
}
