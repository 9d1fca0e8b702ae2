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
    /// A box with no area.
    #[error("empty box: {width}x{height} pixels")]
    EmptyBox {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
    },
    /// A box with no pixel inside the image.
    #[error("box at ({x}, {y}) has no pixel inside the {image_width}x{image_height} image")]
    BoxOutsideImage {
        /// Left column given.
        x: u32,
        /// Top row given.
        y: u32,
        /// Image width.
        image_width: u32,
        /// Image height.
        image_height: u32,
    },
    /// No background pixel to learn a background model from (the box covers the
    /// whole image, or the mask has none).
    #[error("no background pixel: the box covers the whole image or the mask has no background")]
    NoBackground,
    /// No foreground pixel to learn a foreground model from.
    #[error("no foreground pixel in the initial labels")]
    NoForeground,
    /// Two images that must have the same size do not.
    #[error("{what} is {}x{}, the colour image {}x{}", found.0, found.1, expected.0, expected.1)]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The colour image's size.
        expected: (u32, u32),
        /// The input's size.
        found: (u32, u32),
    },
    /// A label mask value that is not 0, 1, 2 or 3.
    #[error("label mask value {value} at ({x}, {y}) is not 0, 1, 2 or 3")]
    InvalidLabel {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// The value.
        value: u8,
    },
    /// A depth image without a single reading (every pixel 0).
    #[error("the depth image has no valid reading (every pixel is 0)")]
    NoValidDepth,
    /// An image above the configured pixel limit, refused before any allocation.
    #[error("the image is {width}x{height} = {} pixels, above the limit of {limit} (GrabCutParams::max_pixels)", u64::from(*width) * u64::from(*height))]
    ImageTooLarge {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// The limit, pixels.
        limit: u64,
    },
    /// A parameter out of its range.
    #[error("invalid parameter {name}: {value}")]
    InvalidParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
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
