//! `grasp segment`: GrabCut from a box, optionally with depth.

use std::path::PathBuf;
use std::time::Instant;

use grabcut::{Depth, GrabCutParams, Init, grabcut};
use serde_json::json;

use crate::cli_error::CliError;
use crate::io;

/// Arguments of `grasp segment`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Colour image (PNG or JPEG).
    #[arg(long)]
    image: PathBuf,
    /// The operator's box: X,Y,W,H in pixels (top-left corner, width, height).
    // A value starting with `-` goes to the box parser, which says why a
    // negative corner is refused, instead of being taken for a flag.
    #[arg(
        long = "box",
        value_name = "X,Y,W,H",
        value_parser = io::parse_box,
        allow_hyphen_values = true
    )]
    rect: io::BoxArg,
    /// Iterations at most (each: cut, assignment, refit; fewer if the energy stops
    /// falling).
    #[arg(long, default_value_t = 5)]
    iters: usize,
    /// Registered depth image: 16-bit single-channel PNG, 0 = no reading.
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Metres per depth unit (0.001 for millimetres).
    #[arg(long, default_value_t = 0.001)]
    depth_scale: f64,
    /// Depth feature units per metre (1000: one unit per millimetre).
    #[arg(long, default_value_t = 1000.0)]
    depth_weight: f64,
    /// Depth feature: `support` (height in front of the support plane fitted
    /// around the box) or `raw` (the depth itself).
    #[arg(long, value_enum, default_value_t = DepthFeatureArg::Support)]
    depth_feature: DepthFeatureArg,
    /// Leave depth out of the boundary term.
    #[arg(long)]
    no_depth_boundary: bool,
    /// Skip the bilateral filter (d = 9, sigma_color = sigma_space = 75).
    #[arg(long)]
    no_filter: bool,
    /// Seed of the k-means initialisation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Region term: `mixture` (OpenCV's: the whole mixture's cost) or
    /// `best-component` (the paper's Eq. 3 with -ln pi, the best component's cost).
    #[arg(long, value_enum, default_value_t = DataTermArg::Mixture)]
    data_term: DataTermArg,
    /// Output mask: 8-bit PNG, 255 object, 0 background.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum DepthFeatureArg {
    Support,
    Raw,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum DataTermArg {
    Mixture,
    BestComponent,
}

/// Prints `{"iterations", "energy", "foreground_pixels", "seconds"}`.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let t0 = Instant::now();
    let rgb = io::read_rgb(&args.image)?;
    let depth = args.depth.as_deref().map(io::read_depth16).transpose()?;
    if !(args.depth_scale.is_finite() && args.depth_scale > 0.0) {
        return Err(CliError::usage(format!(
            "--depth-scale must be a positive number, got {}",
            args.depth_scale
        )));
    }
    let input = if args.no_filter {
        rgb
    } else {
        grabcut::bilateral_filter(&rgb, 9, 75.0, 75.0)
            .map_err(|e| CliError::failure(e.to_string()))?
    };
    let mut params = GrabCutParams::default().with_max_iterations(args.iters);
    params.seed = args.seed;
    params.depth_weight = args.depth_weight;
    params.depth_in_boundary = !args.no_depth_boundary;
    params.depth_feature = match args.depth_feature {
        DepthFeatureArg::Support => grabcut::DepthFeature::AboveSupport,
        DepthFeatureArg::Raw => grabcut::DepthFeature::Raw,
    };
    params.data_term = match args.data_term {
        DataTermArg::Mixture => grabcut::DataTerm::Mixture,
        DataTermArg::BestComponent => grabcut::DataTerm::BestComponent,
    };
    let depth_arg = depth.as_ref().map(|d| Depth {
        image: d,
        scale: args.depth_scale,
    });
    let seg = grabcut(&input, depth_arg, Init::Rect(args.rect.0), &params)
        .map_err(|e| CliError::usage(e.to_string()))?;
    io::write_gray_png(&args.out, &seg.mask())?;
    println!(
        "{}",
        json!({
            "iterations": seg.iterations(),
            "energy": seg.energies().last(),
            "energies": seg.energies(),
            "converged": seg.converged(),
            "foreground_pixels": seg.foreground_pixels(),
            "seconds": t0.elapsed().as_secs_f64(),
        })
    );
    Ok(())
}
