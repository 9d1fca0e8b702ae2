//! `grasp`: the command-line face of the boxgrasp crates.
//!
//! Every subcommand prints one JSON object line on stdout. Errors are one line
//! `error: ...` on stderr with exit code 2 (bad input or usage) or 1 (any other
//! failure); a panic is caught and reported the same way, never shown raw.

mod cli_error;
mod cmd;
mod io;
mod plot;
mod viz;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::cli_error::CliError;

/// Grasp the object an operator boxes on a screen.
#[derive(Debug, Parser)]
#[command(name = "grasp", version, about = "Grasp the object an operator boxes on a screen.", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Grey-scale an image, threshold it, and print the threshold and the
    /// foreground's centroid.
    Threshold(cmd::threshold::Args),
    /// Solve a DIMACS max-flow file and print the flow and timings.
    Maxflow(cmd::maxflow::Args),
    /// Segment the object in a box with GrabCut (colour, or colour + depth).
    Segment(cmd::segment::Args),
    /// Solve a batch of inverse-kinematics targets.
    Ik(cmd::ik::Args),
    /// Plan the two-stage grasp motion to a grasp point and write PLAN.json.
    Plan(cmd::plan::Args),
    /// Locate the boxed target in a colour + depth frame: its grasp point.
    Locate(cmd::locate::Args),
    /// Run the whole job on the embedded demo scene (no files needed).
    Demo(cmd::demo::Args),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Threshold(args) => cmd::threshold::run(&args),
        Command::Maxflow(args) => cmd::maxflow::run(&args),
        Command::Segment(args) => cmd::segment::run(&args),
        Command::Ik(args) => cmd::ik::run(&args),
        Command::Plan(args) => cmd::plan::run(&args),
        Command::Locate(args) => cmd::locate::run(&args),
        Command::Demo(args) => cmd::demo::run(&args),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            return CliError::usage(clap_message(&e)).report();
        }
    };
    // No panic reaches the user: a bug is reported as one line with exit code 1.
    std::panic::set_hook(Box::new(|_| {}));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => e.report(),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_owned());
            CliError::failure(format!("internal error (please report): {what}")).report()
        }
    }
}

/// clap's message folded into one line, without its `error: ` prefix, hints and
/// usage block.
fn clap_message(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let parts: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| {
            !l.starts_with("Usage:")
                && !l.starts_with("tip:")
                && !l.starts_with("For more information")
        })
        .filter(|l| !l.is_empty())
        .collect();
    let line = parts.join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line);
    if line.is_empty() {
        "invalid usage (see --help)".to_owned()
    } else {
        format!("{line} (see --help)")
    }
}
