//! The grid solver: 2-D 4- or 8-connected and 3-D 6-connected grids with
//! implicit neighbours.
//!
//! Nothing about the topology is stored: node `p` (in a grid padded by one node on
//! every side, so no neighbour index ever leaves the arrays) has its arcs at
//! `p * K .. p * K + K`; arc `p * K + k` points to `p` plus a step that depends
//! on `k` (and, in 2-D, on `p`'s place in its tile), and directions come in
//! opposite pairs `(k, k ^ 1)`, so the reverse arc is `head * K + (k ^ 1)`. An arc
//! costs its residual alone (4 bytes with i32) plus its original capacity (4
//! more, so capacities can be set anew after a solve), against BK 3.04's 32;
//! the idea is that of Jamriška, Sýkora & Hornung, "Cache-efficient graph cuts
//! on structured grids" (CVPR 2012), with their blocked layout for 2-D grids:
//! nodes stored in 8 x 8 tiles ([`Layout`]).
//!
//! A large grid's solves (fresh and reused) are split in two bands of layers
//! solved in parallel and then joined (`solve_in_parts`). The split depends on
//! the grid's size only, so the result (the residual capacities too) does not
//! depend on the number of threads. Optionally a band still running when the
//! other is done is stopped, and the grid is split in two again at the middle
//! of that band's unsolved layers ([`GridGraph::set_adaptive_split`]): the
//! flow and the cut are still the same with any timing or number of threads
//! (the cut's sink side is the set of nodes that can reach the sink in the
//! final residual graph, the same for every maximum flow), but which maximum
//! flow is found is not.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

use super::capacity::Capacity;
use super::core::{Band, Core, MAX_INDEX, Topology, detach};
use super::{MaxFlow, NodeId, Segment, check_edge_pair, split_residual};
use crate::error::{Error, Result};

/// The neighbourhood of a [`GridGraph`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GridConnectivity {
    /// 2-D: directions 0..4 are +x, -x, +y, -y.
    Four,
    /// 2-D: directions 0..8 are +x, -x, +y, -y, (+x,+y), (-x,-y), (+x,-y), (-x,+y).
    Eight,
    /// 3-D: directions 0..6 are +x, -x, +y, -y, +z, -z.
    Six,
}

const DIRS_4: [(i64, i64, i64); 4] = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)];
const DIRS_8: [(i64, i64, i64); 8] = [
    (1, 0, 0),
    (-1, 0, 0),
    (0, 1, 0),
    (0, -1, 0),
    (1, 1, 0),
    (-1, -1, 0),
    (1, -1, 0),
    (-1, 1, 0),
];
const DIRS_6: [(i64, i64, i64); 6] = [
    (1, 0, 0),
    (-1, 0, 0),
    (0, 1, 0),
    (0, -1, 0),
    (0, 0, 1),
    (0, 0, -1),
];

impl GridConnectivity {
    /// The unit steps `(dx, dy, dz)` of each direction, in direction order.
    #[must_use]
    pub fn directions(self) -> &'static [(i64, i64, i64)] {
        match self {
            Self::Four => &DIRS_4,
            Self::Eight => &DIRS_8,
            Self::Six => &DIRS_6,
        }
    }

    /// The direction opposite to `dir` (`dir ^ 1`).
    #[must_use]
    pub fn opposite(dir: usize) -> usize {
        dir ^ 1
    }
}

/// The extents a grid is stored with: a border of one node all round, and
/// in 2-D whole tiles (so a grid a few nodes wide or high is mostly border).
pub(crate) fn padded_extents(
    width: u32,
    height: u32,
    depth: u32,
    connectivity: GridConnectivity,
) -> (u64, u64, u64) {
    if connectivity == GridConnectivity::Six {
        (
            u64::from(width) + 2,
            u64::from(height) + 2,
            u64::from(depth) + 2,
        )
    } else {
        let tile = |e: u32| (u64::from(e) + 2).next_multiple_of(u64::from(TILE));
        (tile(width), tile(height), 1)
    }
}

/// Where the nodes of the padded grid are stored: 2-D grids in 8 x 8 tiles,
/// the tiles row after row (Jamriška, Sýkora & Hornung's blocked layout), 3-D
/// grids row-major. With rows stored one after the other, a node's neighbours
/// above and below are a row away (16 bytes a node with i32: 16 kB on a 1 MP photo),
/// in other lines and other pages; in a tile, a walk up a tree that wanders
/// a few pixels stays within one kilobyte of nodes and one (4-connected) or
/// two (8-connected) of residuals.
///
/// Node `(px, py, pz)` of the padded grid (interior node `(x, y, z)` is at
/// `(x + 1, y + 1, z + dz)`) is at
/// `pz pw ph + (py >> b) (pw << b) + (py & m) << b + (px >> b) << 2b + (px & m)`
/// with the tile side `1 << b` and `m` one less: `b = 3` in 2-D, and with
/// `b = 0` (3-D) that is row-major order. The padded extents are multiples of
/// the tile side, so a band of whole rows of tiles is a range of nodes (and a
/// very narrow grid is mostly padding: one pixel wide, 8 nodes a row against
/// 3 in row-major order).
#[derive(Debug, Clone, Copy)]
struct Layout {
    /// Padded extents.
    pw: u32,
    ph: u32,
    pd: u32,
    /// Log2 of the tile side.
    b: u32,
    /// The padded z of interior slice 0 (1 in 3-D, 0 in 2-D).
    dz: u32,
}

/// Log2 of a 2-D grid's tile side (8 x 8 tiles).
const TILE_BITS: u32 = 3;
const TILE: u32 = 1 << TILE_BITS;

impl Layout {
    /// The index of padded node `(px, py, pz)`.
    #[inline]
    fn index(self, px: u32, py: u32, pz: u32) -> u32 {
        self.row_base(py, pz) + self.column(px)
    }

    /// The index of interior node `(x, y, z)`.
    #[inline]
    fn interior(self, x: u32, y: u32, z: u32) -> u32 {
        self.index(x + 1, y + 1, z + self.dz)
    }

    /// The part of [`Layout::index`] that depends on the row.
    #[inline]
    fn row_base(self, py: u32, pz: u32) -> u32 {
        let (b, m) = (self.b, (1 << self.b) - 1);
        pz * self.pw * self.ph + (py >> b) * (self.pw << b) + ((py & m) << b)
    }

    /// The part of [`Layout::index`] that depends on the column.
    #[inline]
    fn column(self, px: u32) -> u32 {
        let (b, m) = (self.b, (1 << self.b) - 1);
        ((px >> b) << (2 * b)) + (px & m)
    }

    /// The nodes stored together with padded row `(py, pz)`: its row of
    /// tiles (its row, in 3-D).
    fn unit(self, py: u32, pz: u32) -> Range<usize> {
        let start = self.row_base(py >> self.b << self.b, pz) as usize;
        start..start + (self.pw << self.b) as usize
    }
}

/// How a grid's arcs find their heads; the rest of a grid's topology follows
/// from the arcs per node ([`GridTopology`]).
trait GridSteps: Clone {
    /// Arcs per node: node `p` has arcs `p * K .. p * K + K`.
    const K: u32;
    /// The node arc `a` (of node `a / K`) points to.
    fn head(&self, a: u32) -> u32;
}

/// Row-major order (3-D): arc `p * K + k` points to `p + offset[k]`.
#[derive(Debug, Clone)]
struct RowMajor<const K: usize> {
    offset: [i64; K],
}

impl<const K: usize> GridSteps for RowMajor<K> {
    const K: u32 = K as u32;
    #[inline]
    fn head(&self, a: u32) -> u32 {
        let k = K as u32;
        ((a / k) as i64 + self.offset[(a % k) as usize]) as u32
    }
}

/// Entries of a [`Tiled`] table: a tile's nodes times (up to) 8 arcs.
const TILE_ARCS: usize = (TILE * TILE) as usize * 8;

/// The tiled layout (2-D, [`Layout`]): arc `a = p * K + k` points to
/// `p + step[a mod 64 K]`. The step depends on the direction `k` and on the
/// place of `p` in its tile (`p mod 64`), both read off the arc's low bits
/// (`K` is 4 or 8), so a head is a shift, a mask, a load from a table of
/// at most 2 kB and an add: as cheap as row-major order's
/// `p + offset[k]`. (Computing the step from the tile column and row, with
/// a compare for each, took 1.32x the instructions and 1.2x the time on the
/// 1 MP random 4-connected grid.)
#[derive(Debug, Clone)]
struct Tiled<const K: usize> {
    step: [i32; TILE_ARCS],
}

impl<const K: usize> Tiled<K> {
    /// The steps of `dirs` in a tiled grid `pw` nodes wide (padded).
    fn new(dirs: [(i64, i64, i64); K], pw: u32) -> Self {
        let t = TILE as i32;
        let mut step = [0; TILE_ARCS];
        for p in 0..TILE * TILE {
            let (x, y) = ((p % TILE) as i32, (p / TILE) as i32);
            for (k, &(dx, dy, _)) in dirs.iter().enumerate() {
                // Within a tile a step is 1 along x and TILE along y; to the
                // next tile along x it is a whole tile less the columns
                // crossed back, to the next row of tiles a whole row of
                // tiles (pw TILE) less the rows crossed back.
                let (nx, ny) = (x + dx as i32, y + dy as i32);
                let sx = nx.div_euclid(t) * t * t + nx.rem_euclid(t) - x;
                let sy = ny.div_euclid(t) * (pw as i32 * t) + (ny.rem_euclid(t) - y) * t;
                step[p as usize * K + k] = sx + sy;
            }
        }
        Self { step }
    }
}

impl<const K: usize> GridSteps for Tiled<K> {
    const K: u32 = K as u32;
    #[inline]
    fn head(&self, a: u32) -> u32 {
        let step = self.step[a as usize & ((TILE * TILE) as usize * K - 1)];
        (a / K as u32).wrapping_add_signed(step)
    }
}

/// A grid's arcs: node `p` has arcs `p * K .. p * K + K`, directions in
/// opposite pairs `(k, k ^ 1)`, heads from the layout's [`GridSteps`].
#[derive(Debug, Clone)]
struct GridTopology<S>(S);

impl<S: GridSteps> Topology for GridTopology<S> {
    #[inline]
    fn arcs(&self, i: u32) -> Range<u32> {
        i * S::K..i * S::K + S::K
    }
    #[inline]
    fn head(&self, a: u32) -> u32 {
        self.0.head(a)
    }
    #[inline]
    fn sister(&self, a: u32) -> u32 {
        self.head(a) * S::K + ((a % S::K) ^ 1)
    }
    // A node keeps the arc from its parent: the parent is that arc's tail,
    // `link / K`, with no table lookup on the walks up the trees.
    #[inline]
    fn link(&self, _up: u32, down: u32) -> u32 {
        down
    }
    #[inline]
    fn parent_of(&self, _child: u32, link: u32) -> u32 {
        link / S::K
    }
    #[inline]
    fn link_arcs(&self, child: u32, link: u32) -> (u32, u32) {
        (child * S::K + ((link % S::K) ^ 1), link)
    }
}

/// The topology of a band of `nodes` nodes of a grid, `layer` nodes a layer,
/// numbered from its first node (a whole number of rows of tiles, so a node
/// keeps its place in its tile), whose first arc is the grid's arc `base`.
fn band_of<T: Topology + Clone>(grid: &T, nodes: u32, layer: u32, base: u32) -> BandTopology<T> {
    BandTopology {
        grid: grid.clone(),
        nodes,
        layer,
        base,
    }
}

/// A band of a grid's layers, solved on its own, numbered from its first
/// node: the grid's arcs, except that those of its first and last layers
/// that leave it are skipped (closed both ways), so it never reads or writes
/// past its own arrays.
///
/// The tree links its nodes keep are the whole grid's (`base` more than the
/// band's own arc numbers), so that a band's trees are the grid's as they
/// stand, with no renumbering on the way in or out. (Renumbering them, as
/// before, took two passes over the second band's nodes a round.)
#[derive(Debug, Clone)]
struct BandTopology<T> {
    grid: T,
    nodes: u32,
    layer: u32,
    base: u32,
}

impl<T: Topology> Topology for BandTopology<T> {
    #[inline]
    fn arcs(&self, i: u32) -> Range<u32> {
        self.grid.arcs(i)
    }
    #[inline]
    fn head(&self, a: u32) -> u32 {
        self.grid.head(a)
    }
    #[inline]
    fn sister(&self, a: u32) -> u32 {
        self.grid.sister(a)
    }
    #[inline]
    fn link(&self, up: u32, down: u32) -> u32 {
        self.grid.link(up, down) + self.base
    }
    #[inline]
    fn parent_of(&self, child: u32, link: u32) -> u32 {
        self.grid.parent_of(child, link - self.base)
    }
    #[inline]
    fn link_arcs(&self, child: u32, link: u32) -> (u32, u32) {
        self.grid.link_arcs(child, link - self.base)
    }
    #[inline]
    fn is_border(&self, i: u32) -> bool {
        i < self.layer || i >= self.nodes - self.layer
    }
    #[inline]
    fn leaves(&self, a: u32) -> bool {
        // Below the band, the head wraps to a huge u32.
        self.head(a) >= self.nodes
    }
}

#[derive(Debug, Clone)]
enum Topo {
    Four(GridTopology<Tiled<4>>),
    Eight(GridTopology<Tiled<8>>),
    Six(GridTopology<RowMajor<6>>),
}

/// Runs `$body` with `$t` bound to the concrete topology of a `&Topo`.
macro_rules! with_topo_ref {
    ($topo:expr, $t:ident => $body:expr) => {
        match $topo {
            Topo::Four($t) => $body,
            Topo::Eight($t) => $body,
            Topo::Six($t) => $body,
        }
    };
}

/// Runs `$body` with `$t` bound to the concrete topology of a graph.
macro_rules! with_topo {
    ($self:expr, $t:ident => $body:expr) => {
        with_topo_ref!(&$self.topo, $t => $body)
    };
}

/// A max-flow graph on a regular grid, solved by Boykov-Kolmogorov with implicit
/// neighbour indexing. Node `(x, y, z)` has id `x + width * (y + height * z)`.
///
/// ```
/// use grabcut::maxflow::{GridConnectivity, GridGraph, MaxFlow, Segment};
/// let mut g = GridGraph::<f64>::new_2d(4, 4, GridConnectivity::Eight)?;
/// let corner = g.node(0, 0).unwrap();
/// g.set_terminal_capacities(corner, 1.0, 0.0)?;
/// g.set_terminal_capacities(g.node(3, 3).unwrap(), 0.0, 1.0)?;
/// assert_eq!(g.maxflow()?, 0.0); // no n-links: nothing connects them
/// assert_eq!(g.segment(corner), Some(Segment::Source));
/// # Ok::<(), grabcut::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct GridGraph<C: Capacity> {
    core: Core<C>,
    topo: Topo,
    connectivity: GridConnectivity,
    dims: [u32; 3],
    /// Where each node is stored.
    layout: Layout,
    /// Original capacity of every arc (padded layout).
    original: Vec<C>,
    /// Original terminal capacities of every node (padded layout).
    terminals: Vec<(C, C)>,
    /// Whether a band still running when the other is done is stopped and
    /// split again ([`GridGraph::set_adaptive_split`]).
    adaptive: bool,
    /// Tests: the second band of every round stops after this many growth
    /// steps, so that the bands are split again whatever the timing.
    #[cfg(test)]
    band_budget: Option<u64>,
    /// Tests: the rounds the last solve in parts took.
    #[cfg(test)]
    rounds: usize,
}

impl<C: Capacity> GridGraph<C> {
    /// A `width` x `height` 2-D grid, 4- or 8-connected, with no capacity yet.
    ///
    /// # Errors
    /// [`Error::GridSize`] for a zero dimension or [`GridConnectivity::Six`];
    /// [`Error::TooLarge`] past 32-bit arc indices.
    pub fn new_2d(width: u32, height: u32, connectivity: GridConnectivity) -> Result<Self> {
        if connectivity == GridConnectivity::Six {
            return Err(Error::GridSize {
                width: width.into(),
                height: height.into(),
                depth: 0,
            });
        }
        Self::build(width, height, 1, connectivity)
    }

    /// A `width` x `height` x `depth` 6-connected 3-D grid.
    ///
    /// # Errors
    /// [`Error::GridSize`] for a zero dimension; [`Error::TooLarge`] past 32-bit
    /// arc indices.
    pub fn new_3d(width: u32, height: u32, depth: u32) -> Result<Self> {
        Self::build(width, height, depth, GridConnectivity::Six)
    }

    fn build(width: u32, height: u32, depth: u32, connectivity: GridConnectivity) -> Result<Self> {
        if width == 0 || height == 0 || depth == 0 {
            return Err(Error::GridSize {
                width: width.into(),
                height: height.into(),
                depth: depth.into(),
            });
        }
        let three_d = connectivity == GridConnectivity::Six;
        let (pw, ph, pd) = padded_extents(width, height, depth, connectivity);
        let k = connectivity.directions().len() as u64;
        let nodes = pw * ph * pd;
        if nodes * k > MAX_INDEX {
            return Err(Error::TooLarge {
                what: "grid arcs",
                count: nodes * k,
                limit: MAX_INDEX,
            });
        }
        let offset = |d: &(i64, i64, i64)| d.0 + d.1 * pw as i64 + d.2 * (pw * ph) as i64;
        let topo = match connectivity {
            GridConnectivity::Four => Topo::Four(GridTopology(Tiled::new(DIRS_4, pw as u32))),
            GridConnectivity::Eight => Topo::Eight(GridTopology(Tiled::new(DIRS_8, pw as u32))),
            GridConnectivity::Six => Topo::Six(GridTopology(RowMajor {
                offset: DIRS_6.map(|d| offset(&d)),
            })),
        };
        let layout = Layout {
            pw: pw as u32,
            ph: ph as u32,
            pd: pd as u32,
            b: if three_d { 0 } else { TILE_BITS },
            dz: u32::from(three_d),
        };
        let (n, arcs) = (nodes as usize, (nodes * k) as usize);
        Ok(Self {
            core: Core::new(n, arcs),
            topo,
            connectivity,
            dims: [width, height, depth],
            layout,
            original: vec![C::ZERO; arcs],
            terminals: vec![(C::ZERO, C::ZERO); n],
            adaptive: false,
            #[cfg(test)]
            band_budget: None,
            #[cfg(test)]
            rounds: 0,
        })
    }

    /// The grid's extents `(width, height, depth)` (depth 1 in 2-D).
    #[must_use]
    pub fn dimensions(&self) -> (u32, u32, u32) {
        (self.dims[0], self.dims[1], self.dims[2])
    }

    /// The grid's connectivity.
    #[must_use]
    pub fn connectivity(&self) -> GridConnectivity {
        self.connectivity
    }

    /// The node at `(x, y)` of a 2-D grid (or slice 0 of a 3-D one); `None` outside.
    #[must_use]
    pub fn node(&self, x: u32, y: u32) -> Option<NodeId> {
        self.node_3d(x, y, 0)
    }

    /// The node at `(x, y, z)`; `None` outside the grid.
    #[must_use]
    pub fn node_3d(&self, x: u32, y: u32, z: u32) -> Option<NodeId> {
        let [w, h, d] = self.dims;
        (x < w && y < h && z < d).then(|| NodeId(x + w * (y + h * z)))
    }

    fn coords(&self, node: NodeId) -> Result<(u32, u32, u32)> {
        let [w, h, d] = self.dims;
        let n = u64::from(w) * u64::from(h) * u64::from(d);
        if u64::from(node.0) >= n {
            return Err(Error::NodeOutOfRange {
                node: node.0.into(),
                nodes: n,
            });
        }
        let i = node.0;
        Ok((i % w, (i / w) % h, i / (w * h)))
    }

    /// The padded index of an interior node.
    #[inline]
    fn padded_index(&self, x: u32, y: u32, z: u32) -> u32 {
        self.layout.interior(x, y, z)
    }

    /// Per row `r = y + h z` of the grid, the index of its node `x = 0`
    /// less its column part (add [`Layout::column`] of `x + 1`), and the
    /// nodes stored with it ([`Layout::unit`]).
    fn rows(&self) -> impl Fn(usize) -> (u32, Range<usize>) + Copy + use<C> {
        let h = self.dims[1] as usize;
        let layout = self.layout;
        move |r| {
            let (py, pz) = ((r % h) as u32 + 1, (r / h) as u32 + layout.dz);
            (layout.row_base(py, pz), layout.unit(py, pz))
        }
    }

    fn padded_of(&self, node: NodeId) -> Result<u32> {
        let (x, y, z) = self.coords(node)?;
        Ok(self.padded_index(x, y, z))
    }

    /// Sets the capacities of the edge from `node` to its neighbour in direction
    /// `dir` (see [`GridConnectivity`]): `cap` towards the neighbour, `rev_cap`
    /// back. After a solve the flow is kept where it fits (Kohli & Torr).
    ///
    /// # Errors
    /// [`Error::NodeOutOfRange`], [`Error::NoSuchDirection`],
    /// [`Error::OutsideGrid`] on the border, [`Error::InvalidCapacity`],
    /// [`Error::Overflow`] if `cap + rev_cap` does not fit `C`.
    pub fn set_neighbor_capacities(
        &mut self,
        node: NodeId,
        dir: usize,
        cap: C,
        rev_cap: C,
    ) -> Result<()> {
        let at = self.coords(node)?;
        self.set_neighbor_capacities_at(node, at, dir, cap, rev_cap)
    }

    /// [`GridGraph::set_neighbor_capacities`] for the node at `at`, whose
    /// coordinates the caller knows (the DIMACS build walks the nodes in
    /// order, sparing the divisions).
    pub(crate) fn set_neighbor_capacities_at(
        &mut self,
        node: NodeId,
        at: (u32, u32, u32),
        dir: usize,
        cap: C,
        rev_cap: C,
    ) -> Result<()> {
        let a = self.arc_at(node, at, dir)?;
        check_edge_pair(cap, rev_cap, "a grid edge")?;
        let s = with_topo!(self, t => t.sister(a));
        self.set_arc_pair((a, s), cap, rev_cap)
    }

    /// Sets the edges in direction `dir` of every node at once, in node order:
    /// `caps` holds one capacity per node, used both ways (towards the
    /// neighbour and back); entries of nodes whose neighbour in `dir` is off
    /// the grid are ignored. The same as calling
    /// [`GridGraph::set_neighbor_capacities`] node by node with `(c, c)`,
    /// without its per-node index arithmetic (GrabCut's n-links).
    ///
    /// Before the first solve, blocks of rows are set in parallel (the same
    /// graph with any number of threads).
    ///
    /// # Errors
    /// [`Error::NoSuchDirection`]; [`Error::InvalidParameter`] if `caps` is not
    /// one per node; [`Error::InvalidCapacity`] or [`Error::Overflow`] as
    /// [`GridGraph::set_neighbor_capacities`] for a capacity that is not valid
    /// (the first found). Each edge then has either its old capacities or its
    /// new ones: set them again.
    pub fn set_all_neighbor_capacities(&mut self, dir: usize, caps: &[C]) -> Result<()> {
        let dirs = self.connectivity.directions();
        let &(dx, dy, dz) = dirs.get(dir).ok_or(Error::NoSuchDirection {
            direction: dir,
            neighbours: dirs.len(),
        })?;
        if caps.len() != self.node_count() {
            return Err(Error::InvalidParameter {
                name: "edge capacities (one per node)",
                value: caps.len() as f64,
            });
        }
        if self.core.solves == 0 {
            return self.set_fresh_neighbor_capacities(dir, (dx, dy, dz), caps);
        }
        let [w, h, d] = self.dims.map(i64::from);
        let k = dirs.len();
        let layout = self.layout;
        let mut caps = caps.iter();
        for z in 0..d {
            let z_in = (0..d).contains(&(z + dz));
            for y in 0..h {
                let row = layout.row_base(y as u32 + 1, z as u32 + layout.dz);
                let row_caps = caps.by_ref().take(w as usize);
                if !(z_in && (0..h).contains(&(y + dy))) {
                    row_caps.for_each(drop);
                    continue;
                }
                // The columns whose neighbour along x stays on the grid.
                let (x0, x1) = ((-dx).max(0), w - dx.max(0));
                for (x, &c) in (0..w).zip(row_caps) {
                    if x < x0 || x >= x1 {
                        continue;
                    }
                    check_edge_pair(c, c, "a grid edge")?;
                    let a = (row + layout.column(x as u32 + 1)) * k as u32 + dir as u32;
                    let s = with_topo!(self, t => t.sister(a));
                    self.set_arc_pair((a, s), c, c)?;
                }
            }
        }
        Ok(())
    }

    /// [`GridGraph::set_all_neighbor_capacities`] before the first solve, when
    /// an edge is just its two arcs: every node sets, in its own arcs, the one
    /// in `dir` and the one back from its neighbour the other way (the sister
    /// of that neighbour's arc in `dir`), so blocks of rows write apart and run
    /// in parallel.
    fn set_fresh_neighbor_capacities(
        &mut self,
        dir: usize,
        (dx, dy, dz): (i64, i64, i64),
        caps: &[C],
    ) -> Result<()> {
        let [w, h, d] = self.dims.map(|v| v as usize);
        let k = self.connectivity.directions().len();
        let (rows, layout) = (self.rows(), self.layout);
        let on_grid = |x: i64, y: i64, z: i64| {
            (0..w as i64).contains(&x) && (0..h as i64).contains(&y) && (0..d as i64).contains(&z)
        };
        let arrays = (&mut self.core.rcap[..], &mut self.original[..]);
        let mut blocks = row_blocks(h * d, rows, arrays, k);
        let done =
            crate::parallel::map_each_mut(&mut blocks, |(p0, block_rows, rcap, original)| {
                let mut first = Ok(());
                for r in block_rows.clone() {
                    let (y, z) = ((r % h) as i64, (r / h) as i64);
                    let row = rows(r).0 as usize - *p0;
                    for x in 0..w as i64 {
                        let arcs = (row + layout.column(x as u32 + 1) as usize) * k;
                        let mut set = |slot: usize, c: C| match check_edge_pair(c, c, "a grid edge")
                        {
                            Ok(()) => (rcap[arcs + slot], original[arcs + slot]) = (c, c),
                            Err(e) => {
                                if first.is_ok() {
                                    first = Err(e);
                                }
                            }
                        };
                        if on_grid(x + dx, y + dy, z + dz) {
                            set(dir, caps[r * w + x as usize]);
                        }
                        if on_grid(x - dx, y - dy, z - dz) {
                            let q =
                                ((z - dz) as usize * h + (y - dy) as usize) * w + (x - dx) as usize;
                            set(dir ^ 1, caps[q]);
                        }
                    }
                }
                first
            });
        done.into_iter().collect()
    }

    /// Sets arc `a` to `cap` and its sister `s` to `rev_cap` (checked by the
    /// caller), keeping the flow after a solve.
    fn set_arc_pair(&mut self, (a, s): (u32, u32), cap: C, rev_cap: C) -> Result<()> {
        if self.core.solves == 0 {
            self.core.rcap[a as usize] = cap;
            self.core.rcap[s as usize] = rev_cap;
        } else {
            let (da, ds) = (
                cap.sub(self.original[a as usize]),
                rev_cap.sub(self.original[s as usize]),
            );
            let core = &mut self.core;
            with_topo!(self, t => core.add_arc_capacity(t, a, da, ds))?;
        }
        self.original[a as usize] = cap;
        self.original[s as usize] = rev_cap;
        Ok(())
    }

    /// The padded index of every node, in node order.
    fn padded_indices(&self) -> impl Iterator<Item = u32> + use<C> {
        let [w, h, d] = self.dims;
        let layout = self.layout;
        (0..d).flat_map(move |z| {
            (0..h).flat_map(move |y| {
                let row = layout.row_base(y + 1, z + layout.dz);
                (1..=w).map(move |px| row + layout.column(px))
            })
        })
    }

    /// Sets the terminal capacities of every node, in node order: `caps` holds
    /// one `(source, sink)` per node. The same as calling
    /// [`MaxFlow::set_terminal_capacities`] node by node, without its per-node
    /// index arithmetic (a GrabCut iteration sets them all), and in parallel
    /// over blocks of rows (the result is the same with any number of threads).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `caps` is not one pair per node; as
    /// [`MaxFlow::set_terminal_capacities`] otherwise, the first in node order.
    /// Each node then has either its old capacities or its new ones (the blocks
    /// of rows after the failing node's may have been set): set them again.
    pub fn set_all_terminal_capacities(&mut self, caps: &[(C, C)]) -> Result<()> {
        if caps.len() != self.node_count() {
            return Err(Error::InvalidParameter {
                name: "terminal capacities (one pair per node)",
                value: caps.len() as f64,
            });
        }
        let [w, h, d] = self.dims.map(|v| v as usize);
        let (rows, layout) = (self.rows(), self.layout);
        let solved = self.core.solves > 0;
        let arrays = (&mut self.core.nodes[..], &mut self.terminals[..]);
        let mut blocks = row_blocks(h * d, rows, arrays, 1);
        let done =
            crate::parallel::map_each_mut(&mut blocks, |(p0, block_rows, block, current)| {
                let p0 = *p0;
                let items = block_rows.clone().flat_map(|r| {
                    let row = rows(r).0 as usize - p0;
                    (0..w).map(move |x| {
                        let i = row + layout.column(x as u32 + 1) as usize;
                        (i, caps[r * w + x].0, caps[r * w + x].1)
                    })
                });
                Core::set_terminals_in(block, current, (p0 as u32, solved), items)
            });
        let mut first_error = Ok(());
        for (flow, marks, result) in done {
            self.core.add_terminal_changes(flow, marks)?;
            if first_error.is_ok() {
                first_error = result;
            }
        }
        first_error
    }

    /// Whether node `(x, y)` of a 2-D grid ended on the sink side, without
    /// the coordinate checks of [`MaxFlow::segment`]: `(x, y)` must be on the
    /// grid (off it, the answer is another node's, or an index panic).
    #[inline]
    pub(crate) fn in_sink_2d(&self, x: u32, y: u32) -> bool {
        self.core.in_sink(self.padded_index(x, y, 0))
    }

    /// The side of every node, in node order.
    pub fn segments(&self) -> impl Iterator<Item = Segment> + '_ {
        self.padded_indices().map(|p| {
            if self.core.in_sink(p) {
                Segment::Sink
            } else {
                Segment::Source
            }
        })
    }

    /// The residual capacities `(towards, back)` of the edge from `node` in
    /// direction `dir`.
    ///
    /// # Errors
    /// As [`GridGraph::set_neighbor_capacities`].
    pub fn neighbor_residuals(&self, node: NodeId, dir: usize) -> Result<(C, C)> {
        let a = self.arc_of(node, dir)?;
        let s = with_topo!(self, t => t.sister(a));
        Ok((self.core.rcap[a as usize], self.core.rcap[s as usize]))
    }

    /// The capacities `(towards, back)` of the edge from `node` in direction `dir`,
    /// as last set.
    ///
    /// # Errors
    /// As [`GridGraph::set_neighbor_capacities`].
    pub fn neighbor_capacities(&self, node: NodeId, dir: usize) -> Result<(C, C)> {
        let a = self.arc_of(node, dir)?;
        let s = with_topo!(self, t => t.sister(a));
        Ok((self.original[a as usize], self.original[s as usize]))
    }

    /// The arc from `node` in direction `dir`, checked.
    fn arc_of(&self, node: NodeId, dir: usize) -> Result<u32> {
        let at = self.coords(node)?;
        self.arc_at(node, at, dir)
    }

    /// [`GridGraph::arc_of`] for the node at `(x, y, z)`.
    fn arc_at(&self, node: NodeId, (x, y, z): (u32, u32, u32), dir: usize) -> Result<u32> {
        let dirs = self.connectivity.directions();
        let &(dx, dy, dz) = dirs.get(dir).ok_or(Error::NoSuchDirection {
            direction: dir,
            neighbours: dirs.len(),
        })?;
        let [w, h, d] = self.dims;
        let (nx, ny, nz) = (i64::from(x) + dx, i64::from(y) + dy, i64::from(z) + dz);
        if nx < 0 || ny < 0 || nz < 0 || nx >= w.into() || ny >= h.into() || nz >= d.into() {
            return Err(Error::OutsideGrid {
                node: node.0.into(),
                direction: dir,
            });
        }
        Ok(self.padded_index(x, y, z) * dirs.len() as u32 + dir as u32)
    }

    /// Lets a large grid's solve stop a band that is still running when the
    /// other is done (after a grace of 1/4 of that one's time), and split the
    /// grid again across that band's layers, so that both cores keep working
    /// when the hard part of the grid lies on one side (off by default).
    ///
    /// The flow and the cut do not change: the cut's sink side is the set of
    /// nodes that can reach the sink in the final residual graph, the same for
    /// every maximum flow. But the residual capacities of the edges (which
    /// maximum flow was found) then depend on the timing of the threads, so
    /// leave it off where they must be reproducible. Measured on
    /// `gen_graphs.py`'s GrabCut graph of astronaut at 1 MP, whose halves took
    /// 2.1 and 0.3 s: 1.86-1.98 s a solve (four runs) against 2.19-2.32 s
    /// without it (three runs), each the best of 3 or 5.
    ///
    /// With it on, a solve that has one thread (rayon's pool, or none without
    /// the `rayon` feature) does not split the grid at all: bands solved one
    /// after the other only add the healing of their cuts. Measured with
    /// `RAYON_NUM_THREADS=1`, `grasp maxflow` on the `gen_graphs.py` graphs,
    /// two runs each, against the bands in turn: astronaut at 1 MP 1.54-1.79 s
    /// against 1.98-2.10 s, the 1 MP 4-connected grid 0.21-0.26 s against
    /// 0.27-0.28 s, the others within the noise; with `--then`, astronaut's
    /// 1 MP iteration-2 graph (`dyn_grabcut.py`) solved fresh in 0.46-0.54 s
    /// against 0.68-0.70 s and reused in 0.16-0.20 s against 0.26-0.28 s
    /// (three runs), coffee's at 0.24 MP within the noise.
    ///
    /// ```
    /// use grabcut::maxflow::{GridConnectivity, GridGraph, MaxFlow};
    /// let mut g = GridGraph::<i32>::new_2d(256, 256, GridConnectivity::Four)?;
    /// g.set_adaptive_split(true);
    /// assert_eq!(g.maxflow()?, 0);
    /// # Ok::<(), grabcut::Error>(())
    /// ```
    pub fn set_adaptive_split(&mut self, on: bool) {
        self.adaptive = on;
    }

    /// Bytes of heap memory the graph holds.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.core.heap_bytes()
            + self.original.capacity() * std::mem::size_of::<C>()
            + self.terminals.capacity() * 2 * std::mem::size_of::<C>()
    }
}

/// Nodes per block of the parallel setters (whole rows of tiles).
const BLOCK_NODES: usize = 1 << 14;

/// A block of [`row_blocks`]: its first padded node, its rows, and its parts
/// of two arrays.
type RowBlock<'a, A, B> = (usize, Range<usize>, &'a mut [A], &'a mut [B]);

/// Blocks of grid rows for the parallel setters (`rows` of them, row
/// `r = y + h z` stored among the nodes `row(r).1`, whole rows of tiles in
/// 2-D, [`GridGraph::rows`]): per block, its first padded node, its rows, and
/// the parts of `a` and `b` (`per` entries a node, padded layout) that store
/// them, which are disjoint.
fn row_blocks<'a, A, B>(
    rows: usize,
    row: impl Fn(usize) -> (u32, Range<usize>),
    (mut a, mut b): (&'a mut [A], &'a mut [B]),
    per: usize,
) -> Vec<RowBlock<'a, A, B>> {
    let mut blocks = Vec::new();
    let (mut taken, mut r0) = (0, 0);
    while r0 < rows {
        let p0 = row(r0).1.start;
        let mut r1 = r0 + 1;
        // Rows stored together stay together; past that, up to BLOCK_NODES.
        while r1 < rows
            && (row(r1).1.start == row(r1 - 1).1.start || row(r1 - 1).1.end - p0 < BLOCK_NODES)
        {
            r1 += 1;
        }
        let p1 = row(r1 - 1).1.end;
        let (_, rest) = std::mem::take(&mut a).split_at_mut((p0 - taken) * per);
        let (block_a, rest) = rest.split_at_mut((p1 - p0) * per);
        a = rest;
        let (_, rest) = std::mem::take(&mut b).split_at_mut((p0 - taken) * per);
        let (block_b, rest) = rest.split_at_mut((p1 - p0) * per);
        b = rest;
        taken = p1;
        blocks.push((p0, r0..r1, block_a, block_b));
        r0 = r1;
    }
    blocks
}

/// Grids with fewer nodes are solved whole: splitting them gains nothing.
const PARTS_MIN_NODES: usize = 1 << 14;
/// Bands a round of a solve in parts splits its layers into.
const PARTS: usize = 2;
/// Rows (in 3-D, slices) a part has at least.
const PARTS_MIN_ROWS: usize = 8;
/// Rounds of a solve in parts: the first splits the grid in two; each later
/// one splits it again, across the band that was still running when the
/// other finished.
///
/// Reused solves take as many. On astronaut's 0.25 MP reused graph (two
/// threads, two runs each, medians of 7) capping them at 2 or 3, or letting
/// a band of the last round run to its end instead of stopping it, left the
/// solve at 0.020-0.026 s, as with 8 (0.022 and 0.026 s): its serial join
/// (4-10 ms, 139-193 arcs an augmentation) holds the paths across the last
/// cut, whatever the rounds before it.
const ROUNDS: usize = 8;
/// How long, as a fraction of its own time, a band that is done waits for
/// the other to finish before stopping it. On uniform grids the two bands end
/// within a per cent of each other (give or take the VM's noise), and
/// splitting the other again only adds rounds, then each a pass over the
/// grid's second band (its tree links renumbered, and back). Measured on the
/// project's 2-core VM, one solve a run, the binaries alternating, on
/// `gen_graphs.py`'s graphs: at 1/16, in 3-4 of 10 runs the 1 MP random
/// 4-connected grid took 0.117-0.121 s, a band stopped by noise, the others
/// 0.087-0.100 s (splitting the stopped band alone, as before: 0.086-0.100 s
/// in all 10); at 1/4, 0.089-0.098 s in all 10 (the 100^3 volume
/// 0.042-0.046 s; before, 0.042-0.056 s). The photos' hard parts are far
/// more uneven (astronaut 1 MP: halves of 2.1 and 0.3 s), and their solves
/// kept most of the gain: astronaut 1 MP 0.79-0.81 s in 5 runs (1/16:
/// 0.79-0.87 s; before: 0.88-0.90 s), 0.25 MP 0.079-0.091 s in 10 (1/16:
/// 0.076-0.082 s; before: 0.088-0.100 s), coffee 1.5 MP 0.356-0.382 s in 5
/// (before: 0.362-0.401 s). The cost: a solve whose bands end within a
/// quarter of each other is not split again, as the iteration-2 graph of
/// `dyn_grabcut.py`'s astronaut 1 MP, solved from scratch in 0.246-0.255 s
/// against 0.220-0.224 s at 1/16 (medians of 7, two runs each).
///
/// Since the bands keep the grid's tree links ([`BandTopology`]) a round no
/// longer costs that pass. Measured again, 1/16 against 1/4, the values
/// alternating: the random grids and the volume in the same times (8 runs
/// each; grid4 0.083-0.095 s against 0.084-0.096 s), coffee 1.5 MP in
/// 0.353-0.375 s against 0.341-0.376 s; astronaut's iteration-2 graphs
/// solved from scratch about a tenth faster at 1/16 (1 MP: 0.212-0.226 s
/// against 0.237-0.263 s), their reused solves in the same times (0.074-0.078
/// s against 0.078-0.081 s). In GrabCut, where the first solve is the
/// iteration-1 graph and the later ones are reused, that is a draw, and the
/// grace stays at 1/4.
const GRACE: f64 = 0.25;
/// A band's state in a round.
const WAITING: u8 = 0;
const RUNNING: u8 = 1;
const DONE: u8 = 2;

impl<C: Capacity> GridGraph<C> {
    /// Nodes per layer and layers along the split direction (rows of tiles
    /// in 2-D, slices in 3-D: the outermost index, so a range of layers is a
    /// range of nodes), if the grid is worth solving in parts.
    fn split_layers(&self) -> Option<(usize, usize)> {
        let Layout { pw, ph, pd, .. } = self.layout;
        let (pw, ph, pd) = (pw as usize, ph as usize, pd as usize);
        let (layer, layers) = if self.connectivity == GridConnectivity::Six {
            (pw * ph, pd)
        } else {
            (pw * TILE as usize, ph / TILE as usize)
        };
        (layer * layers >= PARTS_MIN_NODES && layers >= PARTS * self.min_layers())
            .then_some((layer, layers))
    }

    /// Whether to solve in parts: a grid worth it ([`GridGraph::split_layers`]),
    /// unless the split is adaptive and there is one thread to run the
    /// bands. Then the whole grid is solved at once, which is faster: bands
    /// solved one after the other leave their cuts to be healed after,
    /// work a whole solve never does. (Without the adaptive split the parts
    /// are kept, whatever the threads, so that the residual capacities are
    /// the same with any number of them.)
    fn in_parts(&self) -> bool {
        // Tests that budget the bands are testing the parts, threads or not.
        #[cfg(test)]
        if self.band_budget.is_some() {
            return self.split_layers().is_some();
        }
        self.split_layers().is_some() && !(self.adaptive && crate::parallel::threads() == 1)
    }

    /// The layers a part has at least: [`PARTS_MIN_ROWS`] rows (or slices).
    fn min_layers(&self) -> usize {
        let rows = if self.connectivity == GridConnectivity::Six {
            1
        } else {
            TILE as usize
        };
        PARTS_MIN_ROWS.div_ceil(rows)
    }

    /// The nodes on either side of the cut before layer `c`: the rows (in
    /// 3-D, slices) that have arcs across it.
    fn cut_sides(&self, c: usize, layer: usize) -> Vec<u32> {
        if self.connectivity == GridConnectivity::Six {
            return ((c - 1) * layer..(c + 1) * layer)
                .map(|i| i as u32)
                .collect();
        }
        let py = c as u32 * TILE;
        let layout = self.layout;
        [py - 1, py]
            .into_iter()
            .flat_map(|py| (0..layout.pw).map(move |px| layout.index(px, py, 0)))
            .collect()
    }

    /// A solve in parts (fresh, or `reuse`d from the last solve's flow and
    /// trees), after Liu & Sun ("Parallel graph-cuts by adaptive
    /// bottom-up merging", CVPR 2010): the grid is cut into bands of layers;
    /// each band, with the arcs leaving it closed, is solved on its own (in
    /// parallel); the bands' flows and trees, put back together, are a valid
    /// flow with valid search trees of the whole grid, from which BK continues
    /// once the nodes beside the cuts are active (the same continuation as a
    /// reused solve). When reusing, each band gets the marked nodes it owns,
    /// and its nodes whose tree arc crosses a cut (now closed) are marked too,
    /// so the band repairs them. The result is an exact maximum flow; only the
    /// work is split. The bands work in place: each is a core over its own
    /// slices of the grid's arrays (its tree links still the grid's, read
    /// through its topology), and the arcs leaving it are skipped
    /// ([`BandTopology`]), so a solve in parts takes no memory beyond the
    /// grid's own and copies nothing. (Copying each band out and back, as
    /// before, cost 1.2x the peak memory of a 2100x2100 GrabCut box, and the
    /// 100^3 volume's solve took 1.4-1.5x as long, best of 3 in two runs.)
    ///
    /// Rounds ([`GridGraph::set_adaptive_split`]): the first band to finish
    /// stops the other if it is still running after a grace of [`GRACE`]
    /// times its own time (a photo's hard part is seldom
    /// split evenly: astronaut_1024's halves took 2.1 and 0.3 s). The stopped
    /// band's flow and trees are as valid as a finished band's, with some
    /// nodes still to grow; its layers are halved, and the grid is solved
    /// again from that state (a reused solve, with those nodes active) as two
    /// bands, the whole grid either side of the new cut, and so on for up to
    /// [`ROUNDS`] rounds. So every earlier cut lies inside a band, which
    /// heals it (from the nodes beside it, made active) in parallel with the
    /// other band's work; only the last cut is left to the serial join.
    /// (Splitting the stopped band alone, as before, left every cut to the
    /// join. Measured against that with a [`GRACE`] of 1/16, the binaries
    /// alternating, medians of 5 in three runs, the 2-core VM: the
    /// `gen_graphs.py` GrabCut graphs of astronaut at 1 MP solved in
    /// 0.81-0.83 s against 0.84-0.91 s, at 0.25 MP in 0.075-0.076 s against
    /// 0.094-0.095 s, retina in 0.41-0.43 s against 0.44-0.46 s; the
    /// iteration-2 re-solves of `dyn_grabcut.py`'s astronaut graphs (two
    /// runs) in 0.077-0.078 s against 0.081 s (1 MP) and 0.019 s against
    /// 0.024-0.025 s (0.25 MP). The uniform grids' cost, and the grace that
    /// answers it: [`GRACE`].) The join then starts from the nodes beside
    /// every cut and those still to grow. With one thread the bands run one
    /// after the other, and no band is stopped (with the adaptive split on,
    /// the grid is then solved whole instead: [`GridGraph::in_parts`]).
    ///
    /// What stays serial is the join, and it holds the long paths, which no
    /// band can: any path across the last cut. Counted with two threads on
    /// the 2-core VM, on `dyn_grabcut.py`'s graphs (counters and timers since
    /// removed), the reused solve of astronaut at 0.25 MP took 22-26 ms, of
    /// which the join took 4-8 ms. The join also did 0.57-0.62 M of the
    /// solve's 1.56 M path steps (a whole solve on one thread: 1.53 M), at
    /// 130-137 arcs an augmentation against 38-59 in the bands. Those
    /// distances are real: rebuilding the trees breadth-first before the join
    /// (`Core::reroot`) cost 7-12 ms and left the paths at 132-139 arcs. In
    /// the fresh solve of coffee's 1.5 MP iteration-2 graph, the bands of each
    /// round after the first finished in 0-3 ms. They left the rest to the
    /// join: 114-117 ms of 307-331, at 278-297 arcs an augmentation (traced
    /// again a session later: 65-156 ms of 291-397).
    ///
    /// What two threads gain is bounded by the cores more than by the split.
    /// Traced on coffee's 1.5 MP reused graph (before augmenting paths were
    /// continued, `augment_path` in `core.rs`): the first round's two bands
    /// made 69.6 k and 84.5 k augmentations and 6.5 M and 5.5 M path steps,
    /// about what the whole grid takes on one thread (152 k, 11.3 M), and
    /// the join next to nothing (0.3-0.5 ms); yet each band took 0.09-0.11 s, while
    /// the whole took 0.13-0.19 s on one thread. A band runs at 0.6-0.7 of
    /// one thread's speed while the other runs beside it, presumably for the
    /// memory the two cores share.
    fn solve_in_parts(&mut self, reuse: bool) -> Result<C::Flow> {
        let (layer, layers) = self.split_layers().expect("checked by the caller");
        let k = self.connectivity.directions().len();
        // A reused solve hands each band its marked nodes; a fresh one drops them.
        let mut marked = if reuse {
            self.core.take_marked()
        } else {
            self.core.clear_marks();
            Vec::new()
        };
        // The layers where bands were cut, the layers being split, and the
        // nodes there still to grow (from a band stopped in the last round).
        let mut cuts = Vec::new();
        let (mut region, mut pending) = ((0, layers), Vec::new());
        let mut reuse = reuse;
        for round in 0..ROUNDS {
            #[cfg(test)]
            {
                self.rounds = round + 1;
            }
            // The region still being solved is halved at `mid`; the bands
            // are the whole grid either side of it, so every earlier cut lies
            // inside one, which heals it (from the nodes beside it) while
            // the other band works.
            let (l0, l1) = region;
            let mid = (l0 + l1) / 2;
            let halves = [(l0, mid), (mid, l1)];
            // Per band, the nodes it owns, `from..to`.
            let bands = [(0, mid * layer), (mid * layer, layers * layer)];
            let healing = bands.map(|(from, to)| {
                let inside = |c: &&usize| from < **c * layer && **c * layer < to;
                let sides = cuts
                    .iter()
                    .filter(inside)
                    .flat_map(|&c| self.cut_sides(c, layer));
                sides.collect::<Vec<u32>>()
            });
            cuts.push(mid);
            // Per band, its share of the marked nodes, its nodes whose tree
            // arc leaves it (skipped now: marked for repair), and its share of
            // the nodes still to grow.
            let shares = bands.map(|(from, to)| {
                let own = |i: &u32| (from..to).contains(&(*i as usize));
                let mut crossing = Vec::new();
                if reuse {
                    let outside = |h: u32| (h as usize) < from || (h as usize) >= to;
                    for i in border_nodes(from, to, layer) {
                        let crosses = self.core.parent_link(i as u32).is_some_and(|l| {
                            outside(with_topo!(self, t => t.parent_of(i as u32, l)))
                        });
                        if crosses {
                            crossing.push(i as u32);
                        }
                    }
                }
                let share = |list: &[u32]| list.iter().copied().filter(own).collect();
                let (marked, pending): (Vec<u32>, Vec<u32>) = (share(&marked), share(&pending));
                (marked, crossing, pending)
            });
            let running = [AtomicU8::new(WAITING), AtomicU8::new(WAITING)];
            let stop = [AtomicBool::new(false), AtomicBool::new(false)];
            let (topo, adaptive, time, solves) = (
                &self.topo,
                self.adaptive,
                self.core.time(),
                self.core.solves,
            );
            #[cfg(test)]
            let band_budget = self.band_budget;
            // The bands' disjoint parts of the arrays.
            let all = layers * layer;
            let (n0, n1) = self.core.nodes[..all].split_at_mut(mid * layer);
            let (r0, r1) = self.core.rcap[..all * k].split_at_mut(mid * layer * k);
            let mut work = [(0, n0, r0), (1, n1, r1)];
            let finished = crate::parallel::map_each_mut(&mut work, |(j, nodes, rcap)| {
                let j = *j;
                let (from, to) = bands[j];
                running[j].store(RUNNING, Ordering::Relaxed);
                let started = std::time::Instant::now();
                let (marked, crossing, pending) = &shares[j];
                let local = |i: u32| i - from as u32;
                for &i in crossing {
                    detach(nodes, local(i));
                }
                let mut band = Band::band(nodes, rcap, time, solves);
                for &i in marked {
                    band.keep_mark(local(i));
                }
                for &i in crossing {
                    band.mark(local(i));
                }
                for &i in pending.iter().chain(&healing[j]) {
                    band.activate(local(i));
                }
                #[cfg(test)]
                {
                    band.test_budget = band_budget.filter(|_| j == 1);
                }
                let (n, base) = ((to - from) as u32, (from * k) as u32);
                let done = with_topo_ref!(topo, t => band.solve_until(&band_of(t, n, layer as u32, base), reuse, Some(&stop[j])));
                // With the adaptive split, the first band to finish stops the
                // other, if it is still running after a grace of a fraction
                // of this band's time: its unfinished layers are split again,
                // so both cores keep working. (Bands that end together, as
                // on a uniform grid, are not split again for a few per cent.)
                running[j].store(DONE, Ordering::Relaxed);
                if adaptive && matches!(done, Ok(true)) {
                    let until = started.elapsed().mul_f64(1.0 + GRACE);
                    let other = || running[1 - j].load(Ordering::Relaxed) == RUNNING;
                    while other() && started.elapsed() < until {
                        std::thread::yield_now();
                    }
                    if other() {
                        stop[1 - j].store(true, Ordering::Relaxed);
                    }
                }
                let active = match done {
                    Ok(false) => band.take_active(),
                    _ => Vec::new(),
                };
                let taken = (band.flow, band.time(), band.reroots);
                drop(band);
                let active: Vec<u32> = active.into_iter().map(|i| i + from as u32).collect();
                done.map(|done| (done, taken, active))
            });
            // Only one band can stop (the other finished), but whichever do
            // leave their nodes still to grow in `pending`.
            let mut stopped = Vec::new();
            pending.clear();
            for (j, result) in finished.into_iter().enumerate() {
                let (done, taken, active) = result?;
                if !done {
                    stopped.push(j);
                    pending.extend(active);
                }
                self.core.take_band(taken)?;
            }
            self.core.set_solved();
            marked.clear();
            let &[j] = &stopped[..] else {
                break;
            };
            let next = halves[j];
            if round + 1 == ROUNDS || next.1 - next.0 < PARTS * self.min_layers() {
                break;
            }
            region = next;
            reuse = true;
        }
        self.core.reset_queue();
        for &i in &pending {
            self.core.activate(i);
        }
        for &c in &cuts {
            for i in self.cut_sides(c, layer) {
                self.core.activate(i);
            }
        }
        let core = &mut self.core;
        with_topo!(self, t => core.solve(t, true))
    }
}

/// The first and last layer of the band `from..to` (`layer` nodes each): the
/// nodes with arcs leaving the band, and in 2-D (a layer is a row of tiles)
/// others beside them, whose tree arcs, checked too, stay inside.
fn border_nodes(from: usize, to: usize, layer: usize) -> impl Iterator<Item = usize> {
    (from..(from + layer).min(to)).chain(to.saturating_sub(layer).max(from)..to)
}

impl<C: Capacity> MaxFlow<C> for GridGraph<C> {
    fn node_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    fn set_terminal_capacities(&mut self, node: NodeId, source: C, sink: C) -> Result<()> {
        let p = self.padded_of(node)?;
        self.core
            .set_terminals(p, &mut self.terminals[p as usize], source, sink)
    }

    fn terminal_capacities(&self, node: NodeId) -> Result<(C, C)> {
        Ok(self.terminals[self.padded_of(node)? as usize])
    }

    fn terminal_residuals(&self, node: NodeId) -> Result<(C, C)> {
        Ok(split_residual(self.core.tr(self.padded_of(node)?)))
    }

    fn maxflow(&mut self) -> Result<C::Flow> {
        if self.in_parts() {
            return self.solve_in_parts(self.core.solves > 0);
        }
        let core = &mut self.core;
        with_topo!(self, t => core.solve(t, true))
    }

    fn maxflow_fresh(&mut self) -> Result<C::Flow> {
        if self.in_parts() {
            return self.solve_in_parts(false);
        }
        let core = &mut self.core;
        with_topo!(self, t => core.solve(t, false))
    }

    fn flow(&self) -> C::Flow {
        self.core.flow
    }

    fn segment(&self, node: NodeId) -> Option<Segment> {
        let p = self.padded_of(node).ok()?;
        Some(if self.core.in_sink(p) {
            Segment::Sink
        } else {
            Segment::Source
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The capacity of the cut the graph reports: source links of sink-side
    /// nodes, sink links of source-side nodes, edges from the source side to
    /// the sink side.
    fn cut_capacity(g: &GridGraph<i64>) -> i64 {
        let sides: Vec<Segment> = g.segments().collect();
        let mut cut = 0;
        for (i, &side) in sides.iter().enumerate() {
            let node = NodeId(i as u32);
            let (cs, ct) = g.terminal_capacities(node).unwrap();
            cut += if side == Segment::Source { ct } else { cs };
            for dir in (0..g.connectivity().directions().len()).step_by(2) {
                let Ok((to, back)) = g.neighbor_capacities(node, dir) else {
                    continue; // off the grid
                };
                let (dx, dy, dz) = g.connectivity().directions()[dir];
                let (w, h, _) = g.dimensions();
                let (w, h) = (i64::from(w), i64::from(h));
                let j = (i as i64 + dx + w * (dy + h * dz)) as usize;
                match (side, sides[j]) {
                    (Segment::Source, Segment::Sink) => cut += to,
                    (Segment::Sink, Segment::Source) => cut += back,
                    _ => {}
                }
            }
        }
        cut
    }

    /// Every arc of a tiled grid (several tiles each way, sizes that are not
    /// multiples of a tile) points to the node its direction says, and its
    /// sister points back, for every node and direction, bands included.
    #[test]
    fn tiled_arcs_join_grid_neighbours() {
        for conn in [GridConnectivity::Four, GridConnectivity::Eight] {
            let (w, h) = (21u32, 19u32);
            let g = GridGraph::<i32>::new_2d(w, h, conn).unwrap();
            let k = conn.directions().len() as u32;
            let layout = g.layout;
            assert_eq!((layout.pw % TILE, layout.ph % TILE), (0, 0));
            let mut seen = std::collections::HashSet::new();
            for y in 0..h {
                for x in 0..w {
                    let p = g.padded_index(x, y, 0);
                    assert!(seen.insert(p), "({x}, {y}) shares index {p}");
                    for (dir, &(dx, dy, _)) in conn.directions().iter().enumerate() {
                        let a = p * k + dir as u32;
                        let (px, py) = ((x as i64 + 1 + dx) as u32, (y as i64 + 1 + dy) as u32);
                        let head = with_topo!(g, t => t.head(a));
                        assert_eq!(
                            head,
                            layout.index(px, py, 0),
                            "{conn:?} ({x}, {y}) dir {dir}"
                        );
                        let s = with_topo!(g, t => t.sister(a));
                        assert_eq!(with_topo!(g, t => t.head(s)), p);
                        assert_eq!(with_topo!(g, t => t.sister(s)), a);
                    }
                }
            }
            // A band of the second and third rows of tiles, numbered from its
            // first node: the same arcs, shifted; those leaving it are skipped.
            // Its tree links are the whole grid's, and lead back to the band's
            // own nodes and arcs.
            let layer = layout.pw * TILE;
            let k = conn.directions().len() as u32;
            let band = with_topo!(g, t => {
                let b = band_of(t, 2 * layer, layer, layer * k);
                for i in 0..2 * layer {
                    for a in b.arcs_within(i) {
                        let (j, up) = (b.head(a), b.sister(a));
                        let link = b.link(up, a);
                        assert_eq!(link, t.link(up + layer * k, a + layer * k));
                        assert_eq!(b.parent_of(j, link), i);
                        assert_eq!(b.link_arcs(j, link), (up, a));
                    }
                }
                (0..2 * layer).map(|i| b.arcs_within(i).map(|a| b.head(a)).collect::<Vec<_>>()).collect::<Vec<_>>()
            });
            for (i, heads) in band.iter().enumerate() {
                let p = i as u32 + layer;
                let whole: Vec<u32> = with_topo!(g, t => t.arcs(p).map(|a| t.head(a)).collect());
                let inside: Vec<u32> = whole
                    .into_iter()
                    .filter(|&j| (layer..3 * layer).contains(&j))
                    .map(|j| j - layer)
                    .collect();
                assert_eq!(heads, &inside, "{conn:?} band node {i}");
            }
        }
    }

    /// This crate's tests reset the solver's clock every few hundred rounds
    /// (`TIME_LIMIT`): fresh and reused solves, whole and in parts, must still
    /// end with a flow equal to their cut's capacity (so both are optimal).
    /// Before the distances were reset with the stamps, growth could close a
    /// cycle in a tree here, and the next walk up it never ended.
    #[test]
    fn clock_resets_keep_solves_exact() {
        let mut rng = crate::rng::SplitMix64::new(0x2545_f491_4f6c_dd1d);
        let mut next = move |m: i64| (rng.next_u64() % (m as u64 + 1)) as i64;
        for (w, h, conn) in [
            (70u32, 60u32, GridConnectivity::Eight),
            (160, 130, GridConnectivity::Four),
        ] {
            let mut g = GridGraph::<i64>::new_2d(w, h, conn).unwrap();
            let n = (w * h) as usize;
            for i in 0..n as u32 {
                for dir in (0..conn.directions().len()).step_by(2) {
                    let (c, rc) = (next(20), next(20));
                    // Off-grid edges are refused: skipped.
                    let _ = g.set_neighbor_capacities(NodeId(i), dir, c, rc);
                }
            }
            for round in 0..3 {
                for i in (round..n).step_by(1 + round) {
                    let (a, b) = ((next(60) - 40).max(0), (next(60) - 40).max(0));
                    g.set_terminal_capacities(NodeId(i as u32), a, b).unwrap();
                }
                let f = g.maxflow().unwrap();
                assert!(f > 0);
                assert_eq!(cut_capacity(&g), f, "{conn:?} {w}x{h}, solve {round}");
            }
            assert!(n < PARTS_MIN_NODES || g.split_layers().is_some());
            // The trees were rebuilt along the way (often, in tests).
            assert!(g.core.reroots > 0, "{conn:?} {w}x{h}");
        }
    }

    /// With the adaptive split on and one thread, the grid is solved whole,
    /// to the flow and cut of a solve in parts.
    #[test]
    fn one_thread_solves_whole_grid() {
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut g = GridGraph::<i64>::new_2d(130, 140, GridConnectivity::Eight).unwrap();
        for i in 0..130 * 140 {
            let node = NodeId(i);
            let (a, b) = (rng.next_u64() % 60, rng.next_u64() % 60);
            g.set_terminal_capacities(node, a as i64, b as i64).unwrap();
            for dir in (0..8).step_by(2) {
                let (c, rc) = (rng.next_u64() % 30, rng.next_u64() % 30);
                let _ = g.set_neighbor_capacities(node, dir, c as i64, rc as i64);
            }
        }
        let (mut parts, mut whole) = (g.clone(), g);
        whole.set_adaptive_split(true);
        #[cfg(feature = "rayon")]
        let f = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| whole.maxflow())
            .unwrap();
        #[cfg(not(feature = "rayon"))]
        let f = whole.maxflow().unwrap();
        assert_eq!(whole.rounds, 0, "solved in parts");
        let f_parts = parts.maxflow().unwrap();
        assert!(parts.rounds > 0);
        assert!(f > 0);
        assert_eq!(f, f_parts);
        assert_eq!(cut_capacity(&whole), f);
        assert!(whole.segments().eq(parts.segments()));
    }

    /// Bands stopped mid-solve and split again, round after round (forced by
    /// a step budget on every round's second band, so whatever the timing),
    /// then joined: fresh and reused solves end with the same flow and the
    /// same cut as the whole grid solved in one piece. The budgets run from
    /// "stops at once" to "stops near its end". (The tests' clock wraps every
    /// few hundred ticks, so here bands whose clocks wrapped at different
    /// times meet: this is the test that caught roots re-parented under nodes
    /// whose distances a wrap had set below a root's, see `Core::tick`.)
    #[test]
    fn bands_split_again_solve_exactly() {
        let mut rng = crate::rng::SplitMix64::new(0x9e37_79b9_7f4a_7c15);
        let mut next = move |m: i64| (rng.next_u64() % (m as u64 + 1)) as i64;
        for (w, h, d, conn) in [
            (130u32, 140u32, 1u32, GridConnectivity::Four),
            (128, 150, 1, GridConnectivity::Eight),
            // One tile wide (mostly padding), thousands of rows of tiles.
            (3, 3000, 1, GridConnectivity::Eight),
            (24, 22, 90, GridConnectivity::Six),
        ] {
            let mut g = if conn == GridConnectivity::Six {
                GridGraph::<i64>::new_3d(w, h, d).unwrap()
            } else {
                GridGraph::<i64>::new_2d(w, h, conn).unwrap()
            };
            assert!(g.split_layers().is_some());
            let n = (w * h * d) as usize;
            for i in 0..n as u32 {
                for dir in (0..conn.directions().len()).step_by(2) {
                    let (c, rc) = (next(30), next(30));
                    let _ = g.set_neighbor_capacities(NodeId(i), dir, c, rc);
                }
            }
            for budget in [0, 40, 400, 4000] {
                let (mut split, mut whole) = (g.clone(), g.clone());
                split.band_budget = Some(budget);
                split.set_adaptive_split(true);
                for round in 0..3 {
                    for i in (round..n).step_by(1 + round) {
                        let (a, b) = ((next(90) - 50).max(0), (next(90) - 50).max(0));
                        split
                            .set_terminal_capacities(NodeId(i as u32), a, b)
                            .unwrap();
                        whole
                            .set_terminal_capacities(NodeId(i as u32), a, b)
                            .unwrap();
                    }
                    let f = split.maxflow().unwrap();
                    let core = &mut whole.core;
                    let f_whole = with_topo!(whole, t => core.solve(t, true)).unwrap();
                    let what = format!("{conn:?} budget {budget}, solve {round}");
                    assert!(f > 0, "{what}");
                    assert_eq!(f, f_whole, "{what}");
                    assert_eq!(cut_capacity(&split), f, "{what}");
                    assert!(split.segments().eq(whole.segments()), "{what}");
                    // The small budgets stop a band in every round.
                    assert!(
                        budget > 40 || split.rounds > 2,
                        "{what}: {} rounds",
                        split.rounds
                    );
                }
                // Trees were rebuilt (often, in tests), in the bands or the join.
                assert!(split.core.reroots > 0, "{conn:?} budget {budget}");
            }
        }
    }
}
