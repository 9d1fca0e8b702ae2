//! The Boykov-Kolmogorov algorithm, written once for every topology.
//!
//! Boykov & Kolmogorov, "An experimental comparison of min-cut/max-flow algorithms
//! for energy minimization in vision", PAMI 2004. Two search trees, S rooted at the
//! source and T at the sink, are grown from *active* nodes; when they touch, the
//! path found is augmented by its bottleneck; nodes whose tree arc saturates become
//! *orphans* and are re-adopted (or freed). The trees survive from one augmentation
//! to the next. Each node caches its distance to its terminal (`dist`), valid when
//! its time stamp `ts` equals the current `time`; the adoption test walks up only
//! until it meets a stamped node, and picks the closest valid parent.
//!
//! Terminal links are not arcs: each node holds one signed residual `tr` (> 0:
//! residual from the source, < 0: residual to the sink), as BK's `tr_cap`.
//!
//! Reuse (Kohli & Torr, "Efficiently solving dynamic Markov random fields using
//! graph cuts", ICCV 2005): after a solve, capacities may change; every node whose
//! terminal residual or incident arc changed is *marked*, and the next solve
//! repairs the trees around the marked nodes instead of growing them anew
//! (`reuse_init`, after BK 3.04's `maxflow_reuse_trees_init`).

use std::collections::VecDeque;
use std::ops::{DerefMut, Range};
use std::sync::atomic::{AtomicBool, Ordering};

use super::capacity::Capacity;
use crate::error::{Error, Result};

/// No parent: the node is free.
pub(crate) const NONE: u32 = u32::MAX;
/// The parent is the terminal itself.
pub(crate) const TERMINAL: u32 = u32::MAX - 1;
/// The node lost its parent and waits for adoption.
pub(crate) const ORPHAN: u32 = u32::MAX - 2;
/// Largest usable index (arcs and nodes): the three above are reserved.
pub(crate) const MAX_INDEX: u64 = (u32::MAX - 3) as u64;

/// The clock's last round before the time stamps are reset: the range of the
/// u16 stamps, or a few hundred rounds in this crate's own tests, which so run
/// the reset thousands of times.
const TIME_LIMIT: u16 = if cfg!(test) { 300 } else { u16::MAX - 1 };

/// Augmenting-path steps per node after which a solve rebuilds its trees
/// ([`Core::reroot`]). Measured on a noisy 2-core VM, `grasp segment` over the
/// 34 GrabCut photos (sum of best-of-2 times): with 8, 0.96x the time without
/// rebuilding; with 4, 1.06x the time with 8; with 16, 0.99x; with 32, 0.99x
/// the time with 16. The 1 MP astronaut GrabCut graph's solve: 1.91-2.45 s
/// without (adaptive split), 1.45-1.64 s with 16 (four runs each).
/// In this crate's tests, 1, so that their solves rebuild trees often.
///
/// Every solve counts from zero. Carrying the count into a reused solve, so
/// that it rebuilds its trees once both solves' steps pass the limit (coffee
/// 1.5 MP: iteration 1 ends 15.8 M steps past its rebuild, the reused solve
/// takes 11.3 M of a 24.3 M limit), gained nothing: one thread, medians of
/// 5, alternating, 0.172 and 0.179 s against 0.181 and 0.136 s. Rebuilding
/// the trees at the start of a reused solve, after the repair, left its paths
/// as long (the same graph, one thread: 11.6 M steps against 11.3 M; the
/// flow has that far to go, whatever the old trees' shape) and took
/// 0.170-0.194 s against 0.136-0.161 s (five solves each, two runs).
const REROOT_STEPS: u64 = if cfg!(test) { 1 } else { 16 };

const IS_SINK: u8 = 1;
const MARKED: u8 = 2;
/// A marked node that must be grown again in the repair: an arc of it changed
/// (or, in a band, its tree arc left it). A node marked for its terminal alone
/// needs growing only if it changed trees (see [`Core::reuse_init`]).
const GROW: u8 = 4;

/// How a graph stores its arcs. Both backends keep a node's outgoing arcs
/// contiguous, so iteration is a range.
pub(crate) trait Topology {
    /// The arcs leaving node `i`.
    fn arcs(&self, i: u32) -> Range<u32>;
    /// The node an arc points to.
    fn head(&self, a: u32) -> u32;
    /// The reverse arc.
    fn sister(&self, a: u32) -> u32;
    /// Whether node `i` may have arcs leaving the nodes being solved (a
    /// grid band's first and last layers): only then is [`Topology::leaves`]
    /// asked, of its arcs.
    #[inline]
    fn is_border(&self, _i: u32) -> bool {
        false
    }
    /// Whether arc `a` (of a border node) leaves the nodes being solved: it
    /// is then skipped, as if closed both ways, and its head and sister are
    /// never asked.
    #[inline]
    fn leaves(&self, _a: u32) -> bool {
        false
    }
    /// What a tree node keeps of its tree arc: `up` is the arc from the node
    /// to its parent, `down` the reverse one. Explicit arcs keep `up` (its
    /// head is one load away); grids keep `down`, whose tail is a division
    /// by the arcs per node away ([`Topology::parent_of`]), where the head of
    /// `up` needs a table of offsets. Augmentation and adoption walk tree
    /// paths one parent at a time, each step waiting on the last: on the
    /// GrabCut graphs (paths of about 60 arcs on coffee) this took the solve
    /// to 0.77-0.89x (best of 5, the binaries interleaved); in reruns the
    /// random 4-connected grid and the volume took 0.98-1.03x, the
    /// 8-connected grid 0.93-0.94x (their first runs: 1.11x on the
    /// 8-connected grid, 1.24x on the volume, not seen again).
    #[inline]
    fn link(&self, up: u32, _down: u32) -> u32 {
        up
    }
    /// The parent of `child`, from its [`Topology::link`].
    #[inline]
    fn parent_of(&self, _child: u32, link: u32) -> u32 {
        self.head(link)
    }
    /// The arcs `(up, down)` of `child`'s [`Topology::link`].
    #[inline]
    fn link_arcs(&self, _child: u32, link: u32) -> (u32, u32) {
        (link, self.sister(link))
    }
    /// The arcs of node `i` among the nodes being solved: all of them, but
    /// those of a border node that leave them.
    #[inline]
    fn arcs_within(&self, i: u32) -> impl Iterator<Item = u32> {
        let border = self.is_border(i);
        self.arcs(i).filter(move |&a| !(border && self.leaves(a)))
    }
}

/// The state of one node, kept together: growth and adoption read all of it.
/// 16 bytes with i32 capacities, four to a cache line: augmentation and
/// adoption walk whole tree paths, one dependent load a node, and on GrabCut
/// graphs of 0.24-1.05 M nodes 16-byte nodes took 0.92-0.96x the solve time
/// of 20-byte ones (a u32 stamp and a u16 distance).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node<C> {
    /// The tree arc as the topology keeps it ([`Topology::link`]), or `NONE`,
    /// `TERMINAL`, `ORPHAN`.
    parent: u32,
    /// Active-list link: `NONE` = not queued; the last node links to itself.
    next: u32,
    /// Time stamp of `dist`: the clock ticks once per augmentation and wraps
    /// every 65 534 ticks, when every stamp is reset (`Core::tick`).
    ts: u16,
    /// Distance to the terminal, saturating at 255: a heuristic, but a root's
    /// (1) must stay the least, or growth re-parents roots (`Core::tick`).
    dist: u8,
    /// Signed terminal residual: > 0 from the source, < 0 to the sink.
    pub(crate) tr: C,
    flags: u8,
}

impl<C: Capacity> Node<C> {
    /// Whether the node, its terminal residual become `tr`, needs its tree
    /// repaired (BK 3.04's rule for `mark_node`, a little finer). BK keeps the
    /// invariant that a tree node has `tr != 0` exactly when its parent is the
    /// terminal: orphan adoption never looks at `tr`. So a node needs no repair
    /// only if that still holds and its side is unchanged: `tr = 0` with a node
    /// (or no) parent, or `tr` of its tree's sign with the terminal as parent.
    /// Since the last solve left no path between the trees, such a node opens
    /// none.
    #[inline]
    fn terminal_change_matters(&self, tr: C) -> bool {
        if tr == C::ZERO {
            return self.parent == TERMINAL;
        }
        self.parent != TERMINAL || (tr < C::ZERO) != (self.flags & IS_SINK != 0)
    }

    /// [`Core::add_terminal`] on the node alone: the constant goes to `flow`;
    /// returns whether the node is newly marked for repair (only `solved`,
    /// after a solve; its flag is then set, and the caller lists it).
    fn add_terminal(
        &mut self,
        source: C,
        sink: C,
        flow: &mut C::Flow,
        solved: bool,
    ) -> Result<bool> {
        let (new_tr, m) = terminal_sum(self.tr, source, sink)?;
        *flow = C::flow_add(*flow, m).ok_or_else(flow_overflow::<C>)?;
        self.tr = new_tr;
        let mark = solved && self.terminal_change_matters(new_tr) && self.flags & MARKED == 0;
        if mark {
            self.flags |= MARKED;
        }
        Ok(mark)
    }

    /// [`Core::set_terminals`] on the node alone, as [`Node::add_terminal`].
    fn set_terminals(
        &mut self,
        current: &mut (C, C),
        (source, sink): (C, C),
        flow: &mut C::Flow,
        solved: bool,
    ) -> Result<bool> {
        super::check_capacity(source, "a source link")?;
        super::check_capacity(sink, "a sink link")?;
        let (s0, t0) = *current;
        let mark = self.add_terminal(source.sub(s0), sink.sub(t0), flow, solved)?;
        *current = (source, sink);
        Ok(mark)
    }

    const FREE: Self = Self {
        parent: NONE,
        next: NONE,
        ts: 0,
        dist: 0,
        tr: C::ZERO,
        flags: 0,
    };
}

/// Per-node and per-arc state of the algorithm, over arrays `N` of nodes and
/// `R` of arc residuals: owned by a graph (`Vec`s, the default), or borrowed
/// by a band of a grid's solve in parts (disjoint slices of the grid's own
/// arrays, see [`Core::band`]).
///
/// Aligned to 128 bytes (two cache lines, the unit the L2 prefetcher pairs):
/// the bands of a solve in parts are `Core`s each solved by its own thread,
/// and their hot fields (the clock, the active queue, the arrays' headers)
/// written millions of times a second. When bands were kept side by side in
/// one `Vec`, unaligned, the end of one and the start of the next could share
/// a line, which then bounced between the cores: measured, 1M-node grids (4-,
/// 8-connected, 3-D) solved 1.2-1.3x slower when one more small allocation
/// came first. Aligned, no two cores share a line wherever they live.
#[derive(Debug, Clone)]
#[repr(align(128))]
pub(crate) struct Core<C: Capacity, N = Vec<Node<C>>, R = Vec<C>> {
    pub(crate) nodes: N,
    /// Residual capacity per arc.
    pub(crate) rcap: R,
    queue: [(u32, u32); 2],
    orphans: VecDeque<u32>,
    /// The path being augmented, reused: per side (source tree, sink tree),
    /// (node, tree arc, its sister) per step, from the middle arc up.
    path: [Vec<(u32, u32, u32)>; 2],
    /// Nodes marked since the last solve.
    marked: Vec<u32>,
    time: u16,
    /// The node being grown, kept while it may have more arcs to the other
    /// tree (linked to itself, in no queue).
    current: u32,
    /// Tests: a solve stops after this many growth steps, as if told to.
    #[cfg(test)]
    pub(crate) test_budget: Option<u64>,
    /// How many times the trees were rebuilt ([`Core::reroot`]).
    pub(crate) reroots: u64,
    pub(crate) flow: C::Flow,
    pub(crate) solves: u64,
}

/// A band's borrowed arrays: its nodes and their arcs' residuals.
pub(crate) type Band<'a, C> = Core<C, &'a mut [Node<C>], &'a mut [C]>;

impl<C: Capacity> Core<C> {
    pub(crate) fn new(nodes: usize, arcs: usize) -> Self {
        Self::over(vec![Node::FREE; nodes], vec![C::ZERO; arcs], 0, 0)
    }

    /// Adds a node (general graphs grow).
    pub(crate) fn push_node(&mut self) {
        self.nodes.push(Node::FREE);
    }

    /// Bytes held per node and in total by the arrays here.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node<C>>()
            + self.rcap.capacity() * std::mem::size_of::<C>()
            + self.orphans.capacity() * 4
            + (self.path[0].capacity() + self.path[1].capacity())
                * std::mem::size_of::<(u32, u32, u32)>()
            + self.marked.capacity() * 4
    }

    /// [`Core::set_terminals`] over a range of a core's nodes, `nodes` (its
    /// nodes from `base` on) with their current capacities `current`, so that
    /// ranges can be set in parallel: each item `(i, source, sink)` is the
    /// `i`-th node of the range. Returns the flow folded in and the nodes to
    /// mark (by index in the core, in item order), for [`Core::add_terminal_changes`],
    /// and the first error, where the range stopped.
    pub(crate) fn set_terminals_in(
        nodes: &mut [Node<C>],
        current: &mut [(C, C)],
        (base, solved): (u32, bool),
        items: impl Iterator<Item = (usize, C, C)>,
    ) -> (C::Flow, Vec<u32>, Result<()>) {
        let mut flow = C::ZERO_FLOW;
        let mut marks = Vec::new();
        let mut done = Ok(());
        for (i, source, sink) in items {
            match nodes[i].set_terminals(&mut current[i], (source, sink), &mut flow, solved) {
                Ok(true) => marks.push(base + i as u32),
                Ok(false) => {}
                Err(e) => {
                    done = Err(e);
                    break;
                }
            }
        }
        (flow, marks, done)
    }
}

impl<'a, C: Capacity> Band<'a, C> {
    /// A band of a solve in parts: a core over `nodes` and their arcs'
    /// residuals `rcap`, slices of a solved (or fresh) core's arrays, with
    /// that core's clock and solve count. Its nodes' tree links are read
    /// through the band's topology, and those whose parent is not in the band
    /// must be [`detach`]ed first; its flow starts at zero.
    pub(crate) fn band(
        nodes: &'a mut [Node<C>],
        rcap: &'a mut [C],
        time: u16,
        solves: u64,
    ) -> Self {
        Self::over(nodes, rcap, time, solves)
    }
}

impl<C: Capacity, N, R> Core<C, N, R>
where
    N: DerefMut<Target = [Node<C>]>,
    R: DerefMut<Target = [C]>,
{
    fn over(nodes: N, rcap: R, time: u16, solves: u64) -> Self {
        Self {
            nodes,
            rcap,
            queue: [(NONE, NONE); 2],
            orphans: VecDeque::new(),
            path: [Vec::new(), Vec::new()],
            marked: Vec::new(),
            time,
            current: NONE,
            #[cfg(test)]
            test_budget: None,
            reroots: 0,
            flow: C::ZERO_FLOW,
            solves,
        }
    }

    pub(crate) fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The signed terminal residual of node `i`.
    pub(crate) fn tr(&self, i: u32) -> C {
        self.nodes[i as usize].tr
    }

    #[inline]
    fn is_sink(&self, i: u32) -> bool {
        is_sink(&self.nodes, i)
    }

    #[inline]
    fn set_sink(&mut self, i: u32, sink: bool) {
        let f = &mut self.nodes[i as usize].flags;
        if sink {
            *f |= IS_SINK;
        } else {
            *f &= !IS_SINK;
        }
    }

    /// Whether node `i` ended on the sink side (free nodes count as source side).
    pub(crate) fn in_sink(&self, i: u32) -> bool {
        self.nodes[i as usize].parent != NONE && self.is_sink(i)
    }

    /// Marks a node for tree repair at the next solve (no-op before the first).
    pub(crate) fn mark(&mut self, i: u32) {
        if self.solves == 0 {
            return;
        }
        let f = &mut self.nodes[i as usize].flags;
        if *f & MARKED == 0 {
            self.marked.push(i);
        }
        *f |= MARKED | GROW;
    }

    /// Sets node `i`'s terminal capacities to `source` and `sink` (checked),
    /// where `current` holds the ones it had: the difference goes to
    /// [`Core::add_terminal`], so flow already pushed is kept.
    pub(crate) fn set_terminals(
        &mut self,
        i: u32,
        current: &mut (C, C),
        source: C,
        sink: C,
    ) -> Result<()> {
        let solved = self.solves > 0;
        let node = &mut self.nodes[i as usize];
        if node.set_terminals(current, (source, sink), &mut self.flow, solved)? {
            self.marked.push(i);
        }
        Ok(())
    }

    /// Adds source and sink capacity to a node's terminal links (either may be
    /// negative when changing a solved graph), folding the common part into the
    /// flow as BK's `add_tweights` does: a node's cut cost is
    /// `cs [i in T] + ct [i in S]`, and `(cs, ct) = (m + max(tr, 0), m + max(-tr, 0))`
    /// with `m = min(cs, ct)`, so `m` is a constant of every cut.
    pub(crate) fn add_terminal(&mut self, i: u32, source: C, sink: C) -> Result<()> {
        let solved = self.solves > 0;
        let node = &mut self.nodes[i as usize];
        if node.add_terminal(source, sink, &mut self.flow, solved)? {
            self.marked.push(i);
        }
        Ok(())
    }

    /// Takes in what [`Core::set_terminals_in`] did to a range of nodes.
    ///
    /// # Errors
    /// [`Error::Overflow`] if the total flow does not fit.
    pub(crate) fn add_terminal_changes(&mut self, flow: C::Flow, marks: Vec<u32>) -> Result<()> {
        self.flow = C::flow_sum(self.flow, flow).ok_or_else(flow_overflow::<C>)?;
        self.marked.extend(marks);
        Ok(())
    }

    /// Changes the capacities of arc `a` (from `i` to `j`) and its sister by
    /// `d_fwd` and `d_rev`, keeping the current flow where it still fits. Where the
    /// flow exceeds a new capacity by `d`, the residual would be `-d`: it is set to
    /// 0 and the difference moved to the terminals, by the identity
    /// `[i∈S][j∈T] = [i∈S] + [j∈T] - 1 + [i∈T][j∈S]` (Kohli & Torr's
    /// reparameterisation): `-d` on i's sink link and on j's source link, `-d` on
    /// the sister arc, and `+d` on the constant.
    pub(crate) fn add_arc_capacity<T: Topology>(
        &mut self,
        topo: &T,
        a: u32,
        d_fwd: C,
        d_rev: C,
    ) -> Result<()> {
        let overflow = || Error::Overflow {
            what: "an edge capacity",
            ty: std::any::type_name::<C>(),
        };
        let s = topo.sister(a);
        let (i, j) = (topo.head(s), topo.head(a));
        let mut r_a = self.rcap[a as usize]
            .checked_add(d_fwd)
            .ok_or_else(overflow)?;
        let mut r_s = self.rcap[s as usize]
            .checked_add(d_rev)
            .ok_or_else(overflow)?;
        // Overflow of the pair sum (the residuals of a pair always add up to it).
        r_a.checked_add(r_s).ok_or_else(overflow)?;
        // At most one direction can be negative: the pair sums to cap + rev >= 0.
        if r_a < C::ZERO {
            self.move_edge_excess(i, j, &mut r_a, &mut r_s)?;
        } else if r_s < C::ZERO {
            self.move_edge_excess(j, i, &mut r_s, &mut r_a)?;
        }
        self.rcap[a as usize] = r_a;
        self.rcap[s as usize] = r_s;
        self.mark(i);
        self.mark(j);
        Ok(())
    }

    /// The reparameterisation of [`Core::add_arc_capacity`] for an arc from `u`
    /// to `v` whose residual `r_uv = -d` went negative: set it to 0, take `d` off
    /// the reverse residual, put `-d` on u's sink link and v's source link, and
    /// `+d` on the constant.
    fn move_edge_excess(&mut self, u: u32, v: u32, r_uv: &mut C, r_vu: &mut C) -> Result<()> {
        let d = C::ZERO.checked_sub(*r_uv).ok_or(Error::Overflow {
            what: "an edge capacity",
            ty: std::any::type_name::<C>(),
        })?;
        *r_vu = r_vu.sub(d);
        *r_uv = C::ZERO;
        self.add_terminal(u, C::ZERO, d.neg())?;
        self.add_terminal(v, d.neg(), C::ZERO)?;
        self.flow = C::flow_add(self.flow, d).ok_or_else(flow_overflow::<C>)?;
        Ok(())
    }

    // ----- solving in parts (grids) -----

    /// Node `i`'s [`Topology::link`] to its parent, if it has a node for a
    /// parent.
    pub(crate) fn parent_link(&self, i: u32) -> Option<u32> {
        let p = self.nodes[i as usize].parent;
        (p < ORPHAN).then_some(p)
    }

    /// Takes the list of marked nodes (their flags stay set).
    pub(crate) fn take_marked(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.marked)
    }

    /// Queues a node whose flag is already set for repair (a mark handed over
    /// from the whole graph to a band).
    pub(crate) fn keep_mark(&mut self, i: u32) {
        self.nodes[i as usize].flags |= MARKED;
        self.marked.push(i);
    }

    /// Takes in a solved band's flow, clock and count of tree rebuilds.
    ///
    /// # Errors
    /// [`Error::Overflow`] if the total flow does not fit.
    pub(crate) fn take_band(&mut self, (flow, time, reroots): (C::Flow, u16, u64)) -> Result<()> {
        self.reroots += reroots;
        self.time = self.time.max(time);
        self.flow = C::flow_sum(self.flow, flow).ok_or_else(flow_overflow::<C>)?;
        Ok(())
    }

    /// The clock.
    pub(crate) fn time(&self) -> u16 {
        self.time
    }

    /// After the bands are solved: the state is a valid flow with valid trees,
    /// and the next (reusing) solve continues from it once the nodes next to the
    /// bands' borders are active ([`Core::activate`]).
    pub(crate) fn set_solved(&mut self) {
        self.solves = self.solves.max(1);
    }

    /// Empties the active queue (after bands are solved, in their arrays).
    pub(crate) fn reset_queue(&mut self) {
        self.queue = [(NONE, NONE); 2];
    }

    /// Queues node `i` for growth if it is in a tree.
    pub(crate) fn activate(&mut self, i: u32) {
        if self.nodes[i as usize].parent != NONE {
            self.set_active(i);
        }
    }

    // ----- active queue -----

    #[inline]
    fn set_active(&mut self, i: u32) {
        push_active(&mut self.nodes, &mut self.queue, i);
    }

    fn next_active(&mut self) -> Option<u32> {
        loop {
            let mut i = self.queue[0].0;
            if i == NONE {
                self.queue[0] = self.queue[1];
                self.queue[1] = (NONE, NONE);
                i = self.queue[0].0;
                if i == NONE {
                    return None;
                }
            }
            let n = self.nodes[i as usize].next;
            if n == i {
                self.queue[0] = (NONE, NONE);
            } else {
                self.queue[0].0 = n;
            }
            self.nodes[i as usize].next = NONE;
            if self.nodes[i as usize].parent != NONE {
                return Some(i);
            }
        }
    }

    fn tick(&mut self) {
        if self.time >= TIME_LIMIT {
            // Growth re-parents a node `j` to a tree neighbour `i` when
            // `ts_j <= ts_i` and `dist_j > dist_i`. That never makes a cycle
            // because along every tree arc, child to parent, the stamp grows,
            // or stays and the distance does not grow. Zeroing the stamps alone
            // would break this (old distances under equal stamps): a cycle, and
            // an endless walk. Setting every distance alike keeps it. They
            // are set to 1, a root's distance, not 0: no tree node may be
            // nearer than a root, or growth re-parents the root (its distance
            // 1 > 0) and its terminal residual is lost to the trees. That
            // happened where regions reset by different clocks meet, as in a
            // solve in parts (`GridGraph`), where a band whose clock wrapped
            // borders one whose roots still carry fresh stamps (0, 1): the
            // flow came out short of the maximum.
            self.nodes.iter_mut().for_each(|n| {
                n.ts = 0;
                n.dist = 1;
            });
            self.time = 0;
        }
        self.time += 1;
    }

    // ----- initialisation -----

    /// Saturates the augmenting paths of one and two arcs, source -> i -> j
    /// -> sink and source -> i -> j -> k -> sink through a free `j`, in one
    /// pass over the nodes before the trees are grown: pushing them directly
    /// spares BK the tree growth that would find them and the orphans their
    /// saturation would create. Each node with source residual takes its
    /// one-arc paths first, then its two-arc ones.
    ///
    /// On the 1 MP random 4-connected grid, after the one-arc paths, 44 % of
    /// BK's augmentations per band were of two arcs (127 k of 290 k); with
    /// them pushed too, BK was left with 166 k augmentations and 202 k
    /// orphans instead of 318 k.
    fn push_short_paths<T: Topology>(&mut self, topo: &T) -> Result<()> {
        for i in 0..self.nodes() as u32 {
            self.push_short_paths_from(topo, i, |_| true)?;
        }
        Ok(())
    }

    /// [`Core::push_short_paths`] from node `i`, if it has source residual,
    /// through nodes that are `usable` only.
    #[inline]
    fn push_short_paths_from<T: Topology>(
        &mut self,
        topo: &T,
        i: u32,
        usable: impl Fn(&Node<C>) -> bool,
    ) -> Result<()> {
        let (nodes, rcap) = (&mut *self.nodes, &mut *self.rcap);
        push_short_paths_from(topo, nodes, rcap, &mut self.flow, i, usable)
    }

    /// Forgets the marks: the next solve grows its trees anew anyway.
    pub(crate) fn clear_marks(&mut self) {
        for &i in &self.marked {
            self.nodes[i as usize].flags &= !(MARKED | GROW);
        }
        self.marked.clear();
    }

    fn fresh_init(&mut self) {
        self.queue = [(NONE, NONE); 2];
        self.orphans.clear();
        self.time = 0;
        self.clear_marks();
        for i in 0..self.nodes() as u32 {
            let iu = i as usize;
            self.nodes[iu].next = NONE;
            self.nodes[iu].ts = 0;
            let tr = self.nodes[iu].tr;
            if tr != C::ZERO {
                self.set_sink(i, tr < C::ZERO);
                self.nodes[iu].parent = TERMINAL;
                self.set_active(i);
                self.nodes[iu].dist = 1;
            } else {
                self.nodes[iu].parent = NONE;
            }
        }
    }

    fn reuse_init<T: Topology>(&mut self, topo: &T) -> Result<()> {
        // Nodes already queued from the last solve stay valid; marked ones are
        // processed here (BK 3.04 maxflow_reuse_trees_init).
        self.orphans.clear();
        self.tick();
        let marked = std::mem::take(&mut self.marked);
        // The short paths among marked nodes first, as a fresh solve does
        // (`push_short_paths`): every node whose residuals they change is
        // repaired below, and what they open (arcs back towards the source)
        // joins no tree to the other but through a node that changes trees,
        // and so is grown again. (Pulling flow as well from the unmarked
        // source roots beside marked nodes with sink residual, and marking
        // them, was measured and dropped: on coffee's 1.5 MP reused graph,
        // one thread, it marked 15,116 more nodes and pushed 0.78 M more
        // flow before the trees grew, and the solve took 0.143 and 0.139 s
        // against 0.139 and 0.134 s, medians of 5, alternating: the main
        // loop finds such two-node paths at once itself. Since paths are
        // continued (`augment_path`), these short paths save no time
        // either: without them the same graph took 0.113-0.130 s against
        // 0.116-0.119 s, medians of 7 in four runs each, alternating. They
        // are kept: dropping them gains nothing.)
        for &i in &marked {
            self.push_short_paths_from(topo, i, |n| n.flags & MARKED != 0)?;
        }
        for &i in &marked {
            // Unmark as we go: a neighbour still marked is handled in its own turn.
            let iu = i as usize;
            let grow = self.nodes[iu].flags & GROW != 0;
            self.nodes[iu].flags &= !(MARKED | GROW);
            let tr = self.nodes[iu].tr;
            if tr == C::ZERO {
                self.set_active(i);
                if self.nodes[iu].parent != NONE {
                    orphan_rear(&mut self.nodes, &mut self.orphans, i);
                }
                continue;
            }
            let to_sink = tr < C::ZERO;
            if self.nodes[iu].parent == NONE || self.is_sink(i) != to_sink {
                self.set_active(i);
                self.set_sink(i, to_sink);
                for a in topo.arcs_within(i) {
                    let j = topo.head(a);
                    let ju = j as usize;
                    if self.nodes[ju].flags & MARKED != 0 {
                        // Repaired in its own turn; beside a node that
                        // changed trees, it is grown then.
                        self.nodes[ju].flags |= GROW;
                        continue;
                    }
                    let pj = self.nodes[ju].parent;
                    if pj == topo.link(topo.sister(a), a) {
                        orphan_rear(&mut self.nodes, &mut self.orphans, j);
                    }
                    // j in the other tree with a residual towards/from i: a path may exist.
                    let open = if to_sink {
                        self.rcap[topo.sister(a) as usize]
                    } else {
                        self.rcap[a as usize]
                    };
                    if pj != NONE && self.is_sink(j) != to_sink && open > C::ZERO {
                        self.set_active(j);
                    }
                }
            } else if grow {
                self.set_active(i);
            }
            // Otherwise the node only became a root of the tree it was in
            // (BK 3.04 grows it anyway): the last solve ended with every arc
            // between the trees saturated, and a terminal change opens none,
            // so growing it would find no path.
            self.nodes[iu].parent = TERMINAL;
            self.nodes[iu].ts = self.time;
            self.nodes[iu].dist = 1;
        }
        self.marked = marked;
        self.marked.clear();
        self.adopt_all(topo);
        Ok(())
    }

    // ----- the main loop -----

    /// Runs BK to completion from the current residual graph.
    pub(crate) fn solve<T: Topology>(&mut self, topo: &T, reuse: bool) -> Result<C::Flow> {
        self.solve_until(topo, reuse, None)?;
        Ok(self.flow)
    }

    /// [`Core::solve`], stopping early once `stop` is set (checked before
    /// each growth step, when an augmentation's orphans have all been adopted
    /// or freed, so the flow and the trees are valid). Returns whether the
    /// solve finished; if it stopped, the nodes still to grow are left for
    /// [`Core::take_active`].
    pub(crate) fn solve_until<T: Topology>(
        &mut self,
        topo: &T,
        reuse: bool,
        stop: Option<&AtomicBool>,
    ) -> Result<bool> {
        if reuse && self.solves > 0 {
            self.reuse_init(topo)?;
        } else {
            self.push_short_paths(topo)?;
            self.fresh_init();
        }
        self.current = NONE;
        // Augmenting-path steps since the trees were last rebuilt.
        let (mut work, work_limit) = (0u64, REROOT_STEPS * self.nodes() as u64);
        #[cfg(test)]
        let mut steps = 0u64;
        loop {
            #[cfg(test)]
            let stop = if self.test_budget.is_some_and(|b| steps >= b) {
                Some(&AtomicBool::new(true))
            } else {
                steps += 1;
                stop
            };
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                self.solves += 1;
                return Ok(false);
            }
            let mut i = self.current;
            if i != NONE {
                self.nodes[i as usize].next = NONE;
                if self.nodes[i as usize].parent == NONE {
                    i = NONE;
                }
            }
            if i == NONE {
                match self.next_active() {
                    Some(n) => i = n,
                    None => break,
                }
            }
            let middle = self.grow(topo, i);
            if middle != NONE {
                // Keep i current: it may have more arcs to the other tree.
                self.nodes[i as usize].next = i;
                self.current = i;
                // The path through `middle`, then what is left of it while the
                // lowest orphans it leaves are adopted ([`augment_path`]).
                let mut next = Some(Rest::through(topo, &self.rcap, middle));
                while let Some(at) = next {
                    // A new stamp for the adoption ahead (BK 3.04 takes one
                    // after every growth step; only the adoptions need them,
                    // and fewer stamps mean fewer resets at the wrap of the
                    // 16-bit clock, each a pass over every node).
                    self.tick();
                    let rest = self.augment(topo, at)?;
                    self.adopt_all(topo);
                    work += (self.path[0].len() + self.path[1].len()) as u64;
                    next = rest.filter(|r| self.adopted(r));
                }
                if work > work_limit {
                    work = 0;
                    self.reroot(topo);
                }
            } else {
                self.current = NONE;
            }
        }
        self.current = NONE;
        self.solves += 1;
        Ok(true)
    }

    /// Rebuilds both trees as breadth-first forests from their roots, so that
    /// every tree path is a shortest one, with exact distances stamped.
    ///
    /// BK's trees only ever grow, and adoption re-hangs an orphan wherever a
    /// valid parent is nearest: over many augmentations the paths from the
    /// trees' meeting places back to the terminals lengthen. Where the work of
    /// a solve piles up (the join of a solve in parts, a hard corner of a
    /// photo) they reach hundreds of steps, and every augmentation walks them
    /// twice. [`Core::solve_until`] calls this once the augmenting paths have
    /// taken [`REROOT_STEPS`] steps per node since the last time, in the
    /// spirit of push-relabel's global relabelling (Cherkassky & Goldberg, "On
    /// implementing push-relabel method for the maximum flow problem",
    /// Algorithmica 1997). Every tree node keeps its tree: it can reach its
    /// roots through open arcs within it (its tree path), so the search from
    /// the roots finds it, and its new parent arc is open too. Stamps grow from
    /// child to parent, distances fall: the order growth's re-parenting relies
    /// on ([`Core::tick`]).
    fn reroot<T: Topology>(&mut self, topo: &T) {
        self.reroots += 1;
        self.tick();
        let time = self.time;
        let mut queue: Vec<u32> = Vec::new();
        for i in 0..self.nodes() as u32 {
            let n = &mut self.nodes[i as usize];
            if n.parent == TERMINAL {
                n.ts = time;
                n.dist = 1;
                queue.push(i);
            }
        }
        let mut head = 0;
        while let Some(&i) = queue.get(head) {
            head += 1;
            let sink = self.is_sink(i);
            let d = self.nodes[i as usize].dist.saturating_add(1);
            for a in topo.arcs_within(i) {
                let s = topo.sister(a);
                if !self.open_for_growth(a, s, sink) {
                    continue;
                }
                let j = topo.head(a);
                let nj = &mut self.nodes[j as usize];
                if nj.parent == NONE || nj.ts == time || (nj.flags & IS_SINK != 0) != sink {
                    continue;
                }
                nj.parent = topo.link(s, a);
                nj.ts = time;
                nj.dist = d;
                queue.push(j);
            }
        }
    }

    /// The nodes a stopped solve had still to grow (the active queue and the
    /// node being grown), by index; the queue is left empty.
    pub(crate) fn take_active(&mut self) -> Vec<u32> {
        let mut active = Vec::new();
        if self.current != NONE {
            self.nodes[self.current as usize].next = NONE;
            active.push(self.current);
            self.current = NONE;
        }
        for q in 0..2 {
            let mut i = self.queue[q].0;
            while i != NONE {
                let n = self.nodes[i as usize].next;
                self.nodes[i as usize].next = NONE;
                active.push(i);
                i = if n == i { NONE } else { n };
            }
        }
        self.queue = [(NONE, NONE); 2];
        active
    }

    /// Whether arc `a` (sister `s`) of a node of the sink tree (`sink`) or the
    /// source tree has residual in the direction of growth: out of the node
    /// for S, into it for T.
    #[inline]
    fn open_for_growth(&self, a: u32, s: u32, sink: bool) -> bool {
        let open = if sink {
            self.rcap[s as usize]
        } else {
            self.rcap[a as usize]
        };
        open > C::ZERO
    }

    /// Grows the tree of `i` through its arcs; returns the arc from the source
    /// tree to the sink tree where the trees touch, or `NONE`.
    #[inline]
    fn grow<T: Topology>(&mut self, topo: &T, i: u32) -> u32 {
        let iu = i as usize;
        let sink = self.is_sink(i);
        let (ts_i, dist_i) = (self.nodes[iu].ts, self.nodes[iu].dist);
        for a in topo.arcs_within(i) {
            let s = topo.sister(a);
            if !self.open_for_growth(a, s, sink) {
                continue;
            }
            let j = topo.head(a);
            let ju = j as usize;
            if self.nodes[ju].parent == NONE {
                self.set_sink(j, sink);
                self.nodes[ju].parent = topo.link(s, a);
                self.nodes[ju].ts = ts_i;
                self.nodes[ju].dist = dist_i.saturating_add(1);
                self.set_active(j);
            } else if self.is_sink(j) != sink {
                return if sink { s } else { a };
            } else if self.nodes[ju].ts <= ts_i && self.nodes[ju].dist > dist_i {
                // Heuristic: a shorter path to the terminal through i.
                self.nodes[ju].parent = topo.link(s, a);
                self.nodes[ju].ts = ts_i;
                self.nodes[ju].dist = dist_i.saturating_add(1);
            }
        }
        NONE
    }

    /// Augments the path `at` by its bottleneck ([`augment_path`]), adding it
    /// to the flow; returns what is left of the path.
    fn augment<T: Topology>(&mut self, topo: &T, at: Rest<C>) -> Result<Option<Rest<C>>> {
        let (b, rest) = augment_path(
            topo,
            &mut self.nodes,
            &mut self.rcap,
            &mut self.path,
            &mut self.orphans,
            at,
        );
        self.flow = C::flow_add(self.flow, b).ok_or_else(flow_overflow::<C>)?;
        Ok(rest)
    }

    /// Whether the lowest orphan on each side of the path `at` was adopted,
    /// not freed: the path then goes on through it.
    fn adopted(&self, at: &Rest<C>) -> bool {
        at.node
            .iter()
            .all(|&n| n == NONE || self.nodes[n as usize].parent < ORPHAN)
    }

    /// Adopts or frees every orphan, those the adoptions orphan included.
    fn adopt_all<T: Topology>(&mut self, topo: &T) {
        let (nodes, rcap) = (&mut *self.nodes, &*self.rcap);
        while let Some(i) = self.orphans.pop_front() {
            process_orphan(
                topo,
                nodes,
                rcap,
                &mut self.queue,
                &mut self.orphans,
                self.time,
                i,
            );
        }
    }
}

/// [`Core::push_short_paths_from`] over the arrays it touches, passed apart
/// (see [`augment_path`]), adding what it pushes to `flow`.
///
/// # Errors
/// [`Error::Overflow`] if the flow no longer fits its type.
#[inline(always)]
fn push_short_paths_from<C: Capacity, T: Topology>(
    topo: &T,
    nodes: &mut [Node<C>],
    rcap: &mut [C],
    flow: &mut C::Flow,
    i: u32,
    usable: impl Fn(&Node<C>) -> bool,
) -> Result<()> {
    if nodes[i as usize].tr <= C::ZERO {
        return Ok(());
    }
    for a in topo.arcs_within(i) {
        let nj = &nodes[topo.head(a) as usize];
        if nj.tr < C::ZERO && usable(nj) && push_path(topo, nodes, rcap, flow, i, &[a])? {
            return Ok(());
        }
    }
    for a in topo.arcs_within(i) {
        let j = topo.head(a);
        let nj = &nodes[j as usize];
        if rcap[a as usize] <= C::ZERO || nj.tr != C::ZERO || !usable(nj) {
            continue;
        }
        for b in topo.arcs_within(j) {
            let nk = &nodes[topo.head(b) as usize];
            if nk.tr >= C::ZERO || !usable(nk) {
                continue;
            }
            if push_path(topo, nodes, rcap, flow, i, &[a, b])? {
                return Ok(());
            }
            if rcap[a as usize] <= C::ZERO {
                break;
            }
        }
    }
    Ok(())
}

/// Pushes the bottleneck of the path from the source through `i` and the
/// `arcs` (consecutive, the last one's head with sink residual) to the
/// sink, if it is open, adding it to `flow`; returns whether `i`'s source
/// residual is used up.
///
/// # Errors
/// [`Error::Overflow`] if the flow no longer fits its type.
#[inline(always)]
fn push_path<C: Capacity, T: Topology>(
    topo: &T,
    nodes: &mut [Node<C>],
    rcap: &mut [C],
    flow: &mut C::Flow,
    i: u32,
    arcs: &[u32],
) -> Result<bool> {
    let &last = arcs.last().expect("a path has arcs");
    let k = topo.head(last);
    let (ti, tk) = (nodes[i as usize].tr, nodes[k as usize].tr);
    let mut b = if ti < tk.neg() { ti } else { tk.neg() };
    for &a in arcs {
        let r = rcap[a as usize];
        if r < b {
            b = r;
        }
    }
    if b <= C::ZERO {
        return Ok(false);
    }
    for &a in arcs {
        let s = topo.sister(a);
        rcap[a as usize] = rcap[a as usize].sub(b);
        rcap[s as usize] = rcap[s as usize].add(b);
    }
    nodes[i as usize].tr = ti.sub(b);
    nodes[k as usize].tr = tk.add(b);
    *flow = C::flow_add(*flow, b).ok_or_else(flow_overflow::<C>)?;
    Ok(nodes[i as usize].tr <= C::ZERO)
}

/// Finds a new parent for orphan `i` in its own tree (the closest valid one),
/// or frees it and orphans its children.
///
/// A function of the arrays it touches, passed apart (see [`augment_path`]).
#[inline(always)]
fn process_orphan<C: Capacity, T: Topology>(
    topo: &T,
    nodes: &mut [Node<C>],
    rcap: &[C],
    queue: &mut [(u32, u32); 2],
    orphans: &mut VecDeque<u32>,
    time: u16,
    i: u32,
) {
    let sink = is_sink(nodes, i);
    let mut best = NONE;
    let mut best_d = u32::MAX;
    for a0 in topo.arcs_within(i) {
        // The residual from the candidate parent j towards i (S) or from i to j (T).
        let open = if sink {
            rcap[a0 as usize]
        } else {
            rcap[topo.sister(a0) as usize]
        };
        if open <= C::ZERO {
            continue;
        }
        let j0 = topo.head(a0);
        if is_sink(nodes, j0) != sink || nodes[j0 as usize].parent == NONE {
            continue;
        }
        // Walk up from j0 to a terminal or a node stamped in this round.
        let mut j = j0;
        let mut d = 0u32;
        let valid = loop {
            let ju = j as usize;
            if nodes[ju].ts == time {
                d = d.saturating_add(u32::from(nodes[ju].dist));
                break true;
            }
            let a = nodes[ju].parent;
            d = d.saturating_add(1);
            if a == TERMINAL {
                nodes[ju].ts = time;
                nodes[ju].dist = 1;
                break true;
            }
            if a == ORPHAN {
                break false;
            }
            j = topo.parent_of(j, a);
        };
        if valid {
            if d < best_d {
                best = topo.link(a0, topo.sister(a0));
                best_d = d;
            }
            // Stamp the path with its distances.
            let mut j = j0;
            while nodes[j as usize].ts != time {
                nodes[j as usize].ts = time;
                nodes[j as usize].dist = d.min(u32::from(u8::MAX)) as u8;
                d -= 1;
                j = topo.parent_of(j, nodes[j as usize].parent);
            }
            if best_d == 1 {
                // A root: no parent is nearer, and a later one at the
                // same distance would not be taken.
                break;
            }
        }
    }
    let iu = i as usize;
    if best != NONE {
        nodes[iu].parent = best;
        nodes[iu].ts = time;
        nodes[iu].dist = best_d.saturating_add(1).min(u32::from(u8::MAX)) as u8;
        return;
    }
    nodes[iu].parent = NONE;
    for a0 in topo.arcs_within(i) {
        let j = topo.head(a0);
        let ju = j as usize;
        let pj = nodes[ju].parent;
        if is_sink(nodes, j) != sink || pj == NONE {
            continue;
        }
        let open = if sink {
            rcap[a0 as usize]
        } else {
            rcap[topo.sister(a0) as usize]
        };
        if open > C::ZERO {
            push_active(nodes, queue, j);
        }
        if pj != TERMINAL && pj != ORPHAN && topo.parent_of(j, pj) == i {
            orphan_rear(nodes, orphans, j);
        }
    }
}

/// Whether node `i` is (or was last) in the sink tree.
#[inline(always)]
fn is_sink<C>(nodes: &[Node<C>], i: u32) -> bool {
    nodes[i as usize].flags & IS_SINK != 0
}

/// Queues node `i` at the end of the active list, unless it is queued.
#[inline(always)]
fn push_active<C>(nodes: &mut [Node<C>], queue: &mut [(u32, u32); 2], i: u32) {
    if nodes[i as usize].next == NONE {
        let (first, last) = &mut queue[1];
        if *last != NONE {
            nodes[*last as usize].next = i;
        } else {
            *first = i;
        }
        *last = i;
        nodes[i as usize].next = i;
    }
}

/// Makes `i` an orphan, adopted after those already waiting.
#[inline(always)]
fn orphan_rear<C>(nodes: &mut [Node<C>], orphans: &mut VecDeque<u32>, i: u32) {
    nodes[i as usize].parent = ORPHAN;
    orphans.push_back(i);
}

/// [`Core::augment`] over the arrays it touches, passed apart, so that the
/// compiler knows that writing one does not move another and need not load
/// their bases again after every store (the likely reason, not read off the
/// machine code, why this took the solver's instructions down 12-16 % on
/// the GrabCut graphs: README). Returns the bottleneck, and what is left of
/// the path ([`Rest`]).
///
/// What is left: the update orphans every node whose link towards its
/// terminal saturates, yet below the lowest such node on each side the path
/// is still a tree path, and its middle arc may still be open. Once the
/// adoptions re-hang those lowest orphans, the path goes on from them to
/// their new roots, and only that part is walked; the update still runs
/// over the whole path. Most augmentations are such continuations, often
/// of a path whose root alone ran dry (in the reused solve of coffee's
/// 1.5 MP iteration-2 graph, half the augmentations ended at a sink root).
/// Counted on that graph, one thread (counters since removed): the reused
/// solve made 152.8 k augmentations, 133.9 k of them continuations, and
/// walked 2.49 M steps to update 11.48 M (before: 11.29 M steps, each
/// walked); the fresh solve 315 k, 281.6 k, walking 8.0 M of 26.3 M. Times
/// on the 2-core VM, the solve with and without it alternating in one
/// process, medians of 15, `dyn_grabcut.py`'s four graphs: reused solves
/// 0.82-0.88x (one thread) and 0.79-0.92x (two), fresh ones 0.81-0.90x and
/// 0.78-0.93x. `grasp segment` over the 34 GrabCut photos, one process a
/// photo: 4.01-4.06 s in all against 4.61-4.63 s (two runs each, the
/// binaries alternating), every mask the same.
///
/// Two ways to cut the cost of these walks were measured and dropped. The
/// graphs were `dyn_grabcut.py`'s four, on one thread, with the binaries
/// alternating and medians of 5 over three runs.
/// - Stamping the part of each side's path that stays rooted with the new
///   time and its exact distances, so that the adoptions' walks stop there.
///   On coffee at 1.5 MP this took the adoptions' walk steps from 5.15 M to
///   3.61 M in the reused solve, and from 13.8 M to 8.6 M in the fresh one.
///   The times did not move (0.93-1.06x), presumably because the steps
///   saved were on lines the augmentation had just loaded.
/// - Walking the two sides a step of each in turn, so that their cache
///   misses overlap. The times moved both ways, within the noise
///   (0.85-1.14x).
#[inline(always)]
fn augment_path<C: Capacity, T: Topology>(
    topo: &T,
    nodes: &mut [Node<C>],
    rcap: &mut [C],
    path: &mut [Vec<(u32, u32, u32)>; 2],
    orphans: &mut VecDeque<u32>,
    at: Rest<C>,
) -> (C, Option<Rest<C>>) {
    // 1. Bottleneck, and the path's new part: (node, its tree arc, the arc's
    // sister) per step, from each side's lowest orphan up to its root.
    let (mut b, mut roots) = (at.left, at.roots);
    if at.node[0] != NONE {
        path[0].truncate(at.at[0]);
        roots[0] = walk_to_root::<C, T, false>(topo, nodes, rcap, &mut path[0], at.node[0], &mut b);
        b = lesser(b, nodes[roots[0] as usize].tr);
    }
    if at.node[1] != NONE {
        path[1].truncate(at.at[1]);
        roots[1] = walk_to_root::<C, T, true>(topo, nodes, rcap, &mut path[1], at.node[1], &mut b);
        b = lesser(b, nodes[roots[1] as usize].tr.neg());
    }
    // 2. Augmentation.
    let at = Rest { roots, ..at };
    (b, push_along(topo, nodes, rcap, path, orphans, at, b))
}

/// What is left of an augmenting path after its update: the least residual
/// of the part that stays a tree path, its middle arc and roots (source,
/// sink), and per side (source, sink) the lowest node the update orphaned,
/// `path[side][at]` or, if `at` is the side's length, the side's root
/// (`NONE`: the side lost no link).
#[derive(Clone, Copy)]
struct Rest<C> {
    left: C,
    middle: u32,
    roots: [u32; 2],
    at: [usize; 2],
    node: [u32; 2],
}

impl<C: Capacity> Rest<C> {
    /// A whole path, through `middle`: nothing of it is known yet, as if
    /// the middle arc's two ends had just been orphaned and adopted.
    fn through<T: Topology>(topo: &T, rcap: &[C], middle: u32) -> Self {
        Self {
            left: rcap[middle as usize],
            middle,
            roots: [NONE; 2],
            at: [0; 2],
            node: [topo.head(topo.sister(middle)), topo.head(middle)],
        }
    }
}

/// Pushes `b` along the path noted in `path` (see [`augment_path`]),
/// orphaning every node whose link towards its terminal saturates. Returns
/// what is left of the path ([`Rest`]) if its middle arc kept a residual and
/// some link saturated.
#[inline(always)]
fn push_along<C: Capacity, T: Topology>(
    topo: &T,
    nodes: &mut [Node<C>],
    rcap: &mut [C],
    path: &[Vec<(u32, u32, u32)>; 2],
    orphans: &mut VecDeque<u32>,
    at: Rest<C>,
    b: C,
) -> Option<Rest<C>> {
    let [source_root, sink_root] = at.roots;
    let (middle, mid_s) = (at.middle, topo.sister(at.middle));
    // Arc pair sums were checked when set, so these cannot overflow.
    rcap[mid_s as usize] = rcap[mid_s as usize].add(b);
    rcap[middle as usize] = rcap[middle as usize].sub(b);
    // Per side: where its first (lowest) saturated link is, and the least
    // residual below it, from the middle arc on.
    let mut first = [usize::MAX; 2];
    let mut low = [C::ZERO; 2];
    let mut least = rcap[middle as usize];
    for (k, &(i, a, s)) in path[0].iter().enumerate() {
        rcap[a as usize] = rcap[a as usize].add(b);
        rcap[s as usize] = rcap[s as usize].sub(b);
        if rcap[s as usize] <= C::ZERO {
            if first[0] == usize::MAX {
                (first[0], low[0]) = (k, least);
            }
            orphan_front(nodes, orphans, i);
        }
        least = lesser(least, rcap[s as usize]);
    }
    let source_tr = nodes[source_root as usize].tr.sub(b);
    nodes[source_root as usize].tr = source_tr;
    if source_tr <= C::ZERO {
        if first[0] == usize::MAX {
            (first[0], low[0]) = (path[0].len(), least);
        }
        orphan_front(nodes, orphans, source_root);
    }
    let source_whole = lesser(least, source_tr);
    least = rcap[middle as usize];
    for (k, &(i, a, s)) in path[1].iter().enumerate() {
        rcap[s as usize] = rcap[s as usize].add(b);
        rcap[a as usize] = rcap[a as usize].sub(b);
        if rcap[a as usize] <= C::ZERO {
            if first[1] == usize::MAX {
                (first[1], low[1]) = (k, least);
            }
            orphan_front(nodes, orphans, i);
        }
        least = lesser(least, rcap[a as usize]);
    }
    let sink_tr = nodes[sink_root as usize].tr.add(b);
    nodes[sink_root as usize].tr = sink_tr;
    if sink_tr >= C::ZERO {
        if first[1] == usize::MAX {
            (first[1], low[1]) = (path[1].len(), least);
        }
        orphan_front(nodes, orphans, sink_root);
    }
    let sink_whole = lesser(least, sink_tr.neg());
    if rcap[middle as usize] <= C::ZERO || first == [usize::MAX; 2] {
        return None;
    }
    // A side that lost no link keeps all of its residual, its root's too.
    let kept = |j: usize, whole: C| {
        if first[j] == usize::MAX {
            whole
        } else {
            low[j]
        }
    };
    let node = |j: usize| match first[j] {
        usize::MAX => NONE,
        k => path[j].get(k).map_or(at.roots[j], |e| e.0),
    };
    Some(Rest {
        left: lesser(kept(0, source_whole), kept(1, sink_whole)),
        at: first,
        node: [node(0), node(1)],
        ..at
    })
}

/// The lesser of two capacities.
#[inline(always)]
fn lesser<C: Capacity>(a: C, b: C) -> C {
    if b < a { b } else { a }
}

/// Walks from `i` up its tree to the root, noting each step in `path` (the
/// node and its link's arcs up and down, [`Topology::link_arcs`]) and
/// lowering `b` to the residual of the arc the flow takes: down, parent to
/// child, in the source tree; up in the sink tree (`SINK`). Returns the root.
#[inline(always)]
fn walk_to_root<C: Capacity, T: Topology, const SINK: bool>(
    topo: &T,
    nodes: &[Node<C>],
    rcap: &[C],
    path: &mut Vec<(u32, u32, u32)>,
    mut i: u32,
    b: &mut C,
) -> u32 {
    loop {
        let l = nodes[i as usize].parent;
        if l == TERMINAL {
            return i;
        }
        let (a, s) = topo.link_arcs(i, l);
        let r = if SINK {
            rcap[a as usize]
        } else {
            rcap[s as usize]
        };
        if r < *b {
            *b = r;
        }
        path.push((i, a, s));
        i = topo.parent_of(i, l);
    }
}

/// Makes `i` an orphan, adopted before those already waiting.
#[inline(always)]
fn orphan_front<C>(nodes: &mut [Node<C>], orphans: &mut VecDeque<u32>, i: u32) {
    nodes[i as usize].parent = ORPHAN;
    orphans.push_front(i);
}

/// Makes node `i` of `nodes` an orphan, forgetting its link (its parent is
/// not among `nodes`; the node must be marked, so that it is repaired).
pub(crate) fn detach<C: Capacity>(nodes: &mut [Node<C>], i: u32) {
    let n = &mut nodes[i as usize];
    if n.parent < ORPHAN {
        n.parent = ORPHAN;
    }
}

/// A node's new terminal residual and the constant folded into the flow after
/// `source` and `sink` are added to its terminal links (see
/// [`Core::add_terminal`]), or an overflow.
fn terminal_sum<C: Capacity>(tr: C, source: C, sink: C) -> Result<(C, C)> {
    let overflow = || Error::Overflow {
        what: "a terminal capacity",
        ty: std::any::type_name::<C>(),
    };
    let (cs, ct) = if tr > C::ZERO {
        (source.checked_add(tr).ok_or_else(overflow)?, sink)
    } else {
        (source, sink.checked_sub(tr).ok_or_else(overflow)?)
    };
    let m = if cs < ct { cs } else { ct };
    let new_tr = cs.checked_sub(ct).ok_or_else(overflow)?;
    // The solver negates residuals (a sink link's is -tr): i32::MIN and
    // i64::MIN have no negation. Found by the maxflow_graph fuzz target.
    C::ZERO.checked_sub(new_tr).ok_or_else(overflow)?;
    Ok((new_tr, m))
}

/// The error of a flow that does not fit its type.
fn flow_overflow<C: Capacity>() -> Error {
    Error::Overflow {
        what: "the flow",
        ty: std::any::type_name::<C>(),
    }
}

#[cfg(test)]
mod tests {
    use super::Node;

    /// The node layout the memory figures in the docs rely on.
    #[test]
    fn a_node_takes_16_bytes_with_i32_capacities() {
        assert_eq!(std::mem::size_of::<Node<i32>>(), 16);
        assert_eq!(std::mem::size_of::<Node<f64>>(), 24);
    }
}
