//! `grasp maxflow`: solve a DIMACS max-flow file with our Boykov-Kolmogorov solver.

use std::io::BufReader;
use std::path::PathBuf;
use std::time::Instant;

use grabcut::Error;
use grabcut::maxflow::dimacs::{self, Backend, Built, Problem, TryFromI64};
use grabcut::maxflow::{Capacity, Graph, GridGraph, MaxFlow};
use serde_json::json;

use crate::cli_error::CliError;

/// Arguments of `grasp maxflow`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// DIMACS max-flow file (`p max N M`, `n ID s`, `n ID t`, `a U V CAP`).
    file: PathBuf,
    /// `auto`: `grid` if the graph is one (and not so thin that the grid's
    /// padding would more than double it), else `bk`; `bk`: the general-graph
    /// solver; `grid`: the implicit-grid solver (the non-terminal nodes must
    /// form a row-major 4-/8-connected 2-D or 6-connected 3-D grid); `pr`:
    /// push-relabel on the general graph (faster than BK where flow travels
    /// far through narrow passages, as in GENRMF or random sparse graphs; with
    /// `--then`, the second solve is BK's, reusing its flow). The JSON's
    /// `solver` names the one that ran.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    solver: Solver,
    /// Write the cut here: one ASCII `0` (source side) or `1` (sink side) per node
    /// (with `--then`, the cut of the second problem).
    #[arg(long)]
    cut: Option<PathBuf>,
    /// A second DIMACS file with the same nodes and edges and other capacities
    /// (say, the next GrabCut iteration): after solving FILE, give the graph these
    /// capacities and solve again from the flow and search trees found; the second
    /// problem is also solved from scratch, to compare time and cut.
    #[arg(long, value_name = "FILE2")]
    then: Option<PathBuf>,
    /// With `--then`: how many times to solve FILE, update and solve again, and
    /// solve FILE2 from scratch, one after the other; the times reported are
    /// the medians (as the peer script `dyn_grabcut.py` reports PyMaxflow's),
    /// and each round's is listed.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    reps: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Solver {
    /// The implicit grid if the graph is one (and not mostly padding), else
    /// the general graph.
    Auto,
    /// General graph (CSR arcs).
    Bk,
    /// Implicit grid.
    Grid,
    /// Push-relabel on the general graph.
    Pr,
}

fn input_error(e: Error) -> CliError {
    CliError::usage(e.to_string())
}

fn read_problem(path: &std::path::Path) -> Result<Problem, CliError> {
    let file = std::fs::File::open(path)
        .map_err(|e| CliError::usage(format!("cannot open {}: {e}", path.display())))?;
    dimacs::read(BufReader::with_capacity(1 << 20, file))
        .map_err(|e| CliError::usage(format!("{}: {e}", path.display())))
}

/// Prints `{"nodes", "arcs", "flow", "read_s", "build_s", "solve_s", ...}`.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let t0 = Instant::now();
    let problem = read_problem(&args.file)?;
    let read_s = t0.elapsed().as_secs_f64();
    // i32 capacities when every capacity and sum fits, else i64.
    match solve::<i32>(&problem, args.solver, read_s, args) {
        Err(Failure::Overflow) => match solve::<i64>(&problem, args.solver, read_s, args) {
            Err(Failure::Overflow) => Err(CliError::usage("capacities overflow i64")),
            Err(Failure::Cli(e)) => Err(e),
            Ok(()) => Ok(()),
        },
        Err(Failure::Cli(e)) => Err(e),
        Ok(()) => Ok(()),
    }
}

enum Failure {
    Overflow,
    Cli(CliError),
}

fn classify(e: Error) -> Failure {
    match e {
        Error::Overflow { .. } => Failure::Overflow,
        other => Failure::Cli(input_error(other)),
    }
}

fn solve<C>(problem: &Problem, solver: Solver, read_s: f64, args: &Args) -> Result<(), Failure>
where
    C: Capacity<Flow = i64> + TryFromI64,
{
    let t1 = Instant::now();
    let backend = match solver {
        Solver::Auto => dimacs::to_best::<C>(problem).map_err(classify)?,
        Solver::Grid => Backend::Grid(Box::new(dimacs::to_grid::<C>(problem).map_err(classify)?)),
        Solver::Bk | Solver::Pr => {
            Backend::General(Box::new(dimacs::to_graph::<C>(problem).map_err(classify)?))
        }
    };
    match backend {
        Backend::General(built) => {
            let built = *built;
            let heap = built.graph.heap_bytes();
            let (name, solve) = if solver == Solver::Pr {
                ("pr", Graph::maxflow_push_relabel as Solve<Graph<C>>)
            } else {
                ("bk", Graph::maxflow as Solve<Graph<C>>)
            };
            let ops = Ops {
                build: dimacs::to_graph::<C>,
                update: dimacs::update_graph::<C>,
                solve,
            };
            finish(problem, built, heap, t1, read_s, name, args, ops)
        }
        Backend::Grid(built) => {
            let mut built = *built;
            built.graph.set_adaptive_split(true);
            let heap = built.graph.heap_bytes();
            let ops = Ops {
                build: to_grid::<C>,
                update: dimacs::update_grid::<C>,
                solve: GridGraph::maxflow,
            };
            finish(problem, built, heap, t1, read_s, "grid", args, ops)
        }
    }
}

/// [`dimacs::to_grid`], with the adaptive split on: this command reports the
/// flow and the cut, which do not depend on it.
fn to_grid<C: Capacity + TryFromI64>(p: &Problem) -> grabcut::Result<Built<GridGraph<C>>> {
    let mut built = dimacs::to_grid::<C>(p)?;
    built.graph.set_adaptive_split(true);
    Ok(built)
}

/// How to build a backend's graph from a problem, solve it from scratch and
/// update it (a re-solve after an update is always [`MaxFlow::maxflow`]).
struct Ops<G> {
    build: fn(&Problem) -> grabcut::Result<Built<G>>,
    update: fn(&mut Built<G>, &Problem) -> grabcut::Result<dimacs::Changes>,
    solve: Solve<G>,
}

/// A solve from scratch of a backend's graph.
type Solve<G> = fn(&mut G) -> grabcut::Result<i64>;

#[allow(clippy::too_many_arguments)]
fn finish<C, G>(
    problem: &Problem,
    mut built: Built<G>,
    heap_bytes: usize,
    t1: Instant,
    read_s: f64,
    solver: &str,
    args: &Args,
    ops: Ops<G>,
) -> Result<(), Failure>
where
    C: Capacity<Flow = i64>,
    G: MaxFlow<C>,
{
    let build_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let flow = (ops.solve)(&mut built.graph).map_err(classify)?;
    let solve_s = t2.elapsed().as_secs_f64();
    let total = flow.checked_add(built.constant).ok_or(Failure::Overflow)?;
    let mut then = serde_json::Value::Null;
    let mut cut_problem = problem;
    let second;
    if let Some(path) = &args.then {
        second = read_problem(path).map_err(Failure::Cli)?;
        let mut rounds = Vec::new();
        for round in 0..args.reps {
            if round > 0 {
                built = (ops.build)(problem).map_err(classify)?;
                (ops.solve)(&mut built.graph).map_err(classify)?;
            }
            rounds.push(reuse_round::<C, G>(&mut built, &second, &ops)?);
        }
        let last = rounds.last().expect("at least one round");
        let all = |time: fn(&Round) -> f64| rounds.iter().map(time).collect::<Vec<_>>();
        let (resolve, fresh) = (all(|r| r.resolve_s), all(|r| r.fresh_solve_s));
        let (resolve_s, fresh_solve_s) = (median(&resolve), median(&fresh));
        then = json!({
            "flow": last.flow,
            "fresh_flow": last.fresh_flow,
            "same_cut": rounds.iter().all(|r| r.same_cut),
            "changed_terminals": last.changes.terminals,
            "changed_edges": last.changes.edges,
            "update_s": median(&all(|r| r.update_s)),
            "resolve_s": resolve_s,
            "fresh_build_s": median(&all(|r| r.fresh_build_s)),
            "fresh_solve_s": fresh_solve_s,
            "gain": fresh_solve_s / resolve_s,
            "resolve_all": resolve,
            "fresh_solve_all": fresh,
        });
        cut_problem = &second;
    }
    if let Some(path) = &args.cut {
        std::fs::write(path, built.cut_bytes::<C>(cut_problem)).map_err(|e| {
            Failure::Cli(CliError::failure(format!(
                "cannot write {}: {e}",
                path.display()
            )))
        })?;
    }
    println!(
        "{}",
        json!({
            "nodes": problem.nodes,
            "arcs": problem.arcs.len(),
            "flow": total,
            "read_s": read_s,
            "build_s": build_s,
            "solve_s": solve_s,
            "solver": solver,
            "capacity_type": std::any::type_name::<C>(),
            "graph_mb": heap_bytes as f64 / 1e6,
            "peak_rss_mb": peak_rss_mb(),
            "then": then,
        })
    );
    Ok(())
}

/// One round of `--then`: the solved graph `built` updated to `second` and
/// solved again, and `second` solved from scratch (flows with the problem's
/// constant `s -> t` flow).
struct Round {
    changes: dimacs::Changes,
    flow: i64,
    fresh_flow: i64,
    same_cut: bool,
    update_s: f64,
    resolve_s: f64,
    fresh_build_s: f64,
    fresh_solve_s: f64,
}

fn reuse_round<C, G>(built: &mut Built<G>, second: &Problem, ops: &Ops<G>) -> Result<Round, Failure>
where
    C: Capacity<Flow = i64>,
    G: MaxFlow<C>,
{
    let t3 = Instant::now();
    let changes = (ops.update)(built, second).map_err(classify)?;
    let update_s = t3.elapsed().as_secs_f64();
    let t4 = Instant::now();
    let flow = built.graph.maxflow().map_err(classify)?;
    let resolve_s = t4.elapsed().as_secs_f64();
    let t5 = Instant::now();
    let mut fresh = (ops.build)(second).map_err(classify)?;
    let fresh_build_s = t5.elapsed().as_secs_f64();
    let t6 = Instant::now();
    let fresh_flow = (ops.solve)(&mut fresh.graph).map_err(classify)?;
    let fresh_solve_s = t6.elapsed().as_secs_f64();
    let total = |flow: i64, constant: i64| flow.checked_add(constant).ok_or(Failure::Overflow);
    Ok(Round {
        changes,
        flow: total(flow, built.constant)?,
        fresh_flow: total(fresh_flow, fresh.constant)?,
        same_cut: fresh.cut_bytes::<C>(second) == built.cut_bytes::<C>(second),
        update_s,
        resolve_s,
        fresh_build_s,
        fresh_solve_s,
    })
}

/// The median of a non-empty list (the mean of the middle two if even).
fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The process's peak resident set (Linux `VmHWM`), if known.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1e3)
}
