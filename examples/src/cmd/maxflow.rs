//! `grasp maxflow`: solve a DIMACS max-flow file with our Boykov-Kolmogorov solver.

use std::io::BufReader;
use std::path::PathBuf;
use std::time::Instant;

use grabcut::Error;
use grabcut::maxflow::dimacs::{self, Built, Problem, TryFromI64};
use grabcut::maxflow::{Capacity, MaxFlow};
use serde_json::json;

use crate::cli_error::CliError;

/// Arguments of `grasp maxflow`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// DIMACS max-flow file (`p max N M`, `n ID s`, `n ID t`, `a U V CAP`).
    file: PathBuf,
    /// `bk`: the general-graph solver; `grid`: the implicit-grid solver (the
    /// non-terminal nodes must form a row-major 4-/8-connected 2-D or 6-connected
    /// 3-D grid).
    #[arg(long, value_enum, default_value_t = Solver::Bk)]
    solver: Solver,
    /// Write the cut here: one ASCII `0` (source side) or `1` (sink side) per node.
    #[arg(long)]
    cut: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Solver {
    /// General graph (CSR arcs).
    Bk,
    /// Implicit grid.
    Grid,
}

fn input_error(e: Error) -> CliError {
    CliError::usage(e.to_string())
}

/// Prints `{"nodes", "arcs", "flow", "read_s", "build_s", "solve_s", ...}`.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let t0 = Instant::now();
    let file = std::fs::File::open(&args.file)
        .map_err(|e| CliError::usage(format!("cannot open {}: {e}", args.file.display())))?;
    let problem = dimacs::read(BufReader::with_capacity(1 << 20, file))
        .map_err(|e| CliError::usage(format!("{}: {e}", args.file.display())))?;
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
    match solver {
        Solver::Bk => {
            let built = dimacs::to_graph::<C>(problem).map_err(classify)?;
            let heap = built.graph.heap_bytes();
            finish(problem, built, heap, t1, read_s, "bk", args)
        }
        Solver::Grid => {
            let built = dimacs::to_grid::<C>(problem).map_err(classify)?;
            let heap = built.graph.heap_bytes();
            finish(problem, built, heap, t1, read_s, "grid", args)
        }
    }
}

fn finish<C, G>(
    problem: &Problem,
    mut built: Built<G>,
    heap_bytes: usize,
    t1: Instant,
    read_s: f64,
    solver: &str,
    args: &Args,
) -> Result<(), Failure>
where
    C: Capacity<Flow = i64>,
    G: MaxFlow<C>,
{
    let build_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let flow = built.graph.maxflow().map_err(classify)?;
    let solve_s = t2.elapsed().as_secs_f64();
    let total = flow.checked_add(built.constant).ok_or(Failure::Overflow)?;
    if let Some(path) = &args.cut {
        std::fs::write(path, built.cut_bytes::<C>(problem)).map_err(|e| {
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
        })
    );
    Ok(())
}

/// The process's peak resident set (Linux `VmHWM`), if known.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1e3)
}
