//! Push-relabel, for the graphs BK is slow on.
//!
//! BK's augmenting paths and orphan adoption suit vision graphs: short paths,
//! trees that change a little at a time. On graphs where flow has far to go
//! through narrow passages (Goldberg's GENRMF frames, random sparse graphs)
//! its adoptions walk ever longer tree paths that lead to other orphans: on
//! a 32 x 32 x 64 GENRMF graph (65 k nodes, 0.3 M arcs), in one
//! `bench_peers.py` run (medians of 3, the project's 2-core VM),
//! Kolmogorov's BK took 15.4 s, Hochbaum's pseudoflow 0.14 s and this 0.15 s;
//! in the run after it our BK took 3.8 s, Kolmogorov's 16.1 s.
//!
//! This is Goldberg & Tarjan's push-relabel ("A new approach to the
//! maximum-flow problem", JACM 1988) as Cherkassky & Goldberg made it fast
//! ("On implementing push-relabel method for the maximum flow problem",
//! Algorithmica 1997): the highest active label first, global relabelling
//! (exact distances to the sink by a backward breadth-first search, every
//! so much relabelling work) and the gap heuristic (when no node is left at
//! some distance, every node above it can no longer reach the sink). Only
//! its first phase runs: it ends with a maximum *preflow*, whose excesses sit
//! at nodes that cannot reach the sink. The caller returns them to the
//! source links they came from (the second phase, done by BK on the
//! residual graph: see `Graph::maxflow_push_relabel`), which leaves a flow of
//! the same value from which BK continues.

use super::capacity::Capacity;
use super::core::Topology;
use crate::error::{Error, Result};

/// No node.
const NIL: u32 = u32::MAX;
/// Relabelling work counted per relabel beside the arcs it scans, and the
/// weight of the node count in the work allowed between global relabels
/// (Cherkassky & Goldberg's `BETA` and `ALPHA`).
const RELABEL_COST: u64 = 12;
const NODE_WEIGHT: u64 = 6;

/// Labels and lists of one solve.
struct State<F> {
    /// Distance label: a lower bound on the residual distance to the sink,
    /// exact after a global relabel; `n` for nodes that cannot reach it.
    label: Vec<u32>,
    excess: Vec<F>,
    /// The arc to scan next (the current-arc of Goldberg & Tarjan).
    current: Vec<u32>,
    /// Per label below `n`: a stack of the active nodes (lazily cleaned: a
    /// node popped with another label or no excess is skipped) ...
    active: Vec<u32>,
    next_active: Vec<u32>,
    /// ... and a doubly linked list of every node with that label, for gaps.
    first: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// The highest label with an active node (an upper bound), and with any.
    top_active: u32,
    top: u32,
}

impl<F: Copy> State<F> {
    fn new(n: usize, zero: F) -> Self {
        Self {
            label: vec![0; n],
            excess: vec![zero; n],
            current: vec![0; n],
            active: vec![NIL; n + 1],
            next_active: vec![NIL; n],
            first: vec![NIL; n + 1],
            next: vec![NIL; n],
            prev: vec![NIL; n],
            top_active: 0,
            top: 0,
        }
    }

    fn push_active(&mut self, v: u32) {
        let d = self.label[v as usize];
        self.next_active[v as usize] = self.active[d as usize];
        self.active[d as usize] = v;
        self.top_active = self.top_active.max(d);
    }

    fn insert(&mut self, v: u32) {
        let d = self.label[v as usize] as usize;
        let head = self.first[d];
        self.next[v as usize] = head;
        self.prev[v as usize] = NIL;
        if head != NIL {
            self.prev[head as usize] = v;
        }
        self.first[d] = v;
        self.top = self.top.max(d as u32);
    }

    fn remove(&mut self, v: u32) {
        let d = self.label[v as usize] as usize;
        let (p, q) = (self.prev[v as usize], self.next[v as usize]);
        if p == NIL {
            self.first[d] = q;
        } else {
            self.next[p as usize] = q;
        }
        if q != NIL {
            self.prev[q as usize] = p;
        }
    }
}

/// Runs push-relabel's first phase on the residual graph `topo` / `rcap`
/// with signed terminal residuals `tr` (> 0 from the source, < 0 to the
/// sink), in place. Returns the flow sent into the sink and each node's
/// excess (what it could not pass on); on return `tr` holds each node's
/// remaining sink residual (<= 0).
///
/// # Errors
/// [`Error::Overflow`] if an excess or the flow does not fit `C::Flow`.
pub(crate) fn max_preflow<C: Capacity, T: Topology>(
    topo: &T,
    tr: &mut [C],
    rcap: &mut [C],
) -> Result<(C::Flow, Vec<C::Flow>)> {
    let n = tr.len();
    let nl = n as u32;
    let mut st = State::new(n, C::ZERO_FLOW);
    let mut flow = C::ZERO_FLOW;
    let overflow = || Error::Overflow {
        what: "an excess of push-relabel",
        ty: std::any::type_name::<C::Flow>(),
    };
    // Saturate every source link.
    for (t, e) in tr.iter_mut().zip(&mut st.excess) {
        if *t > C::ZERO {
            *e = t.to_flow();
            *t = C::ZERO;
        }
    }
    let arcs: u64 = (0..nl).map(|v| topo.arcs(v).len() as u64).sum();
    let budget = 2 * (NODE_WEIGHT * n as u64 + arcs);
    let mut work = 0u64;
    global_relabel(topo, tr, rcap, &mut st);
    loop {
        // The highest active node.
        let v = loop {
            let d = st.top_active;
            let v = st.active[d as usize];
            if v == NIL {
                if d == 0 {
                    break NIL;
                }
                st.top_active -= 1;
                continue;
            }
            st.active[d as usize] = st.next_active[v as usize];
            if st.label[v as usize] == d && st.excess[v as usize] > C::ZERO_FLOW {
                break v;
            }
        };
        if v == NIL {
            break;
        }
        work += discharge(topo, tr, rcap, &mut st, v, &mut flow).ok_or_else(overflow)?;
        if work > budget {
            work = 0;
            global_relabel(topo, tr, rcap, &mut st);
        }
    }
    Ok((flow, st.excess))
}

/// Pushes `v`'s excess to the sink and down admissible arcs (to neighbours
/// one label lower), relabelling it when none is left, until the excess is
/// gone or `v` can no longer reach the sink. Returns the relabelling work,
/// `None` on overflow.
fn discharge<C: Capacity, T: Topology>(
    topo: &T,
    tr: &mut [C],
    rcap: &mut [C],
    st: &mut State<C::Flow>,
    v: u32,
    flow: &mut C::Flow,
) -> Option<u64> {
    let n = tr.len() as u32;
    let vu = v as usize;
    let mut work = 0;
    loop {
        // A node with sink residual has label 1: its link to the sink
        // (label 0) is admissible.
        if tr[vu] < C::ZERO {
            let d = min_capacity(st.excess[vu], tr[vu].neg());
            tr[vu] = tr[vu].add(d);
            st.excess[vu] = C::flow_sub(st.excess[vu], d)?;
            *flow = C::flow_add(*flow, d)?;
            if st.excess[vu] <= C::ZERO_FLOW {
                return Some(work);
            }
        }
        let dv = st.label[vu];
        let arcs = topo.arcs(v);
        let mut a = st.current[vu].max(arcs.start);
        while a < arcs.end {
            let r = rcap[a as usize];
            let w = topo.head(a);
            if r > C::ZERO && st.label[w as usize] + 1 == dv {
                let d = min_capacity(st.excess[vu], r);
                let s = topo.sister(a);
                rcap[a as usize] = r.sub(d);
                rcap[s as usize] = rcap[s as usize].add(d);
                let wu = w as usize;
                if st.excess[wu] <= C::ZERO_FLOW {
                    st.push_active(w);
                }
                st.excess[wu] = C::flow_add(st.excess[wu], d)?;
                st.excess[vu] = C::flow_sub(st.excess[vu], d)?;
                if st.excess[vu] <= C::ZERO_FLOW {
                    st.current[vu] = a;
                    return Some(work);
                }
            }
            a += 1;
        }
        // Relabel: one above the lowest neighbour with residual towards it.
        let mut lowest = n;
        let mut at = arcs.start;
        for a in arcs.clone() {
            if rcap[a as usize] > C::ZERO {
                let d = st.label[topo.head(a) as usize];
                if d < lowest {
                    lowest = d;
                    at = a;
                }
            }
        }
        work += RELABEL_COST + arcs.len() as u64;
        st.remove(v);
        if st.first[dv as usize] == NIL {
            // A gap at dv: nothing above it reaches the sink.
            for d in dv + 1..=st.top {
                let mut u = st.first[d as usize];
                while u != NIL {
                    st.label[u as usize] = n;
                    u = st.next[u as usize];
                }
                st.first[d as usize] = NIL;
            }
            st.top = dv.saturating_sub(1);
            st.label[vu] = n;
            return Some(work);
        }
        debug_assert!(lowest >= dv, "labels must stay valid");
        let new = (lowest + 1).min(n);
        st.label[vu] = new;
        if new >= n {
            return Some(work);
        }
        st.insert(v);
        st.current[vu] = at;
    }
}

/// `min(excess, cap)` as a capacity (the excess is positive).
#[inline]
fn min_capacity<C: Capacity>(excess: C::Flow, cap: C) -> C {
    if cap.to_flow() <= excess {
        cap
    } else {
        C::from_flow(excess).unwrap_or(cap)
    }
}

/// Exact distances to the sink (backward breadth-first search over residual
/// arcs from the nodes with sink residual), and the lists rebuilt from them.
fn global_relabel<C: Capacity, T: Topology>(
    topo: &T,
    tr: &[C],
    rcap: &[C],
    st: &mut State<C::Flow>,
) {
    let n = tr.len();
    let nl = n as u32;
    st.label.iter_mut().for_each(|d| *d = nl);
    st.active.iter_mut().for_each(|h| *h = NIL);
    st.first.iter_mut().for_each(|h| *h = NIL);
    st.top_active = 0;
    st.top = 0;
    let mut queue: Vec<u32> = (0..nl).filter(|&v| tr[v as usize] < C::ZERO).collect();
    for &v in &queue {
        st.label[v as usize] = 1;
    }
    let mut head = 0;
    while let Some(&w) = queue.get(head) {
        head += 1;
        let d = st.label[w as usize] + 1;
        if d >= nl {
            continue;
        }
        for a in topo.arcs(w) {
            let u = topo.head(a);
            if st.label[u as usize] == nl && rcap[topo.sister(a) as usize] > C::ZERO {
                st.label[u as usize] = d;
                queue.push(u);
            }
        }
    }
    for v in 0..nl {
        let vu = v as usize;
        st.current[vu] = topo.arcs(v).start;
        if st.label[vu] < nl {
            st.insert(v);
            if st.excess[vu] > C::ZERO_FLOW {
                st.push_active(v);
            }
        }
    }
}
