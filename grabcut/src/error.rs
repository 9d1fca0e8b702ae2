//! The crate's one error type.

/// Everything that can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A node index is not in the graph.
    #[error("node {node} is out of range: the graph has {nodes} nodes")]
    NodeOutOfRange {
        /// The index given.
        node: u64,
        /// The number of nodes.
        nodes: u64,
    },
    /// An edge index is not in the graph.
    #[error("edge {edge} is out of range: the graph has {edges} edges")]
    EdgeOutOfRange {
        /// The index given.
        edge: u64,
        /// The number of edges.
        edges: u64,
    },
    /// An edge from a node to itself.
    #[error("edge from node {node} to itself")]
    SelfLoop {
        /// The node.
        node: u64,
    },
    /// A capacity that is negative where only non-negative ones are allowed, or not
    /// a finite number.
    #[error("invalid capacity {value} for {what}: capacities must be finite and non-negative")]
    InvalidCapacity {
        /// What the capacity was for.
        what: &'static str,
        /// The value given, as f64.
        value: f64,
    },
    /// Integer capacities whose sum, or the flow, does not fit the capacity type.
    #[error("capacity overflow: {what} does not fit the capacity type {ty}")]
    Overflow {
        /// What overflowed.
        what: &'static str,
        /// The capacity type.
        ty: &'static str,
    },
    /// More nodes or arcs than 32-bit indices can address.
    #[error("graph too large: {what} ({count}) exceeds the limit {limit}")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// How many were asked for.
        count: u64,
        /// The largest number allowed.
        limit: u64,
    },
    /// A grid with a zero or too large dimension.
    #[error("invalid grid size {width}x{height}x{depth}")]
    GridSize {
        /// Columns.
        width: u64,
        /// Rows.
        height: u64,
        /// Slices (1 for a 2-D grid).
        depth: u64,
    },
    /// A neighbour direction that this grid's connectivity does not have.
    #[error("direction {direction} does not exist in a grid with {neighbours} neighbours per node")]
    NoSuchDirection {
        /// The direction index given.
        direction: usize,
        /// Neighbours per node.
        neighbours: usize,
    },
    /// A grid node has no neighbour in the asked direction (it is on the border).
    #[error("node {node} has no neighbour in direction {direction} (grid border)")]
    OutsideGrid {
        /// The node.
        node: u64,
        /// The direction index.
        direction: usize,
    },
    /// A DIMACS graph asked of the grid solver is not a regular grid.
    #[error("not a grid graph: {reason}")]
    NotAGrid {
        /// Why.
        reason: String,
    },
    /// A malformed DIMACS max-flow file.
    #[error("DIMACS line {line}: {message}")]
    Dimacs {
        /// 1-based line number (0 when the problem concerns the whole file).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
