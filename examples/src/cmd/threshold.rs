//! `grasp threshold`: grey-scale, global threshold, centroid of the foreground.

use std::path::PathBuf;

use grasp::binarize::{self, Histogram, Moments};
use serde_json::json;

use crate::cli_error::CliError;
use crate::io;

/// Arguments of `grasp threshold`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Colour or grey image (PNG or JPEG).
    #[arg(long)]
    image: PathBuf,
    /// Threshold rule: `paper` (iterative, Eq. 9-11) or `otsu`.
    #[arg(long, value_enum, default_value_t = Method::Paper)]
    method: Method,
    /// Write the binary image (255 where grey > threshold) to this PNG.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    /// The paper's iterative threshold from the midpoint of the grey range.
    Paper,
    /// Otsu's between-class-variance maximum.
    Otsu,
}

/// Prints `{"threshold", "iterations", "foreground_pixels", "centroid": [u, v]}`.
/// `iterations` is null for Otsu; `centroid` is null when nothing is above the
/// threshold.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let rgb = io::read_rgb(&args.image)?;
    if rgb.width() == 0 || rgb.height() == 0 {
        return Err(CliError::usage(format!(
            "image {} has no pixels",
            args.image.display()
        )));
    }
    let grey = binarize::to_gray(&rgb);
    let hist = Histogram::from_image(&grey);
    let empty = |e: binarize::Error| CliError::usage(e.to_string());
    let (threshold, level, iterations) = match args.method {
        Method::Paper => {
            let t = binarize::iterative_level(&hist).map_err(empty)?;
            (t.threshold, t.level, Some(t.iterations))
        }
        Method::Otsu => {
            let l = binarize::otsu_level(&hist).map_err(empty)?;
            (f64::from(l), l, None)
        }
    };
    let moments = Moments::from_gray_above(&grey, level);
    if let Some(out) = &args.out {
        io::write_gray_png(out, &binarize::threshold(&grey, level))?;
    }
    let centroid = moments.centroid().map(|c| [c.x, c.y]);
    println!(
        "{}",
        json!({
            "threshold": threshold,
            "iterations": iterations,
            "foreground_pixels": moments.m00 as u64,
            "centroid": centroid,
        })
    );
    Ok(())
}
