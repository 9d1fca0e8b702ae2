//! Reading and writing the files of `../shared/DESIGN.md`, with messages that
//! name the file.

use std::path::Path;

use grasp::binarize::image::{self, GrayImage, RgbImage};

use crate::cli_error::CliError;

/// Opens and decodes an image file; `what` names it in messages.
fn decode(path: &Path, what: &str) -> Result<image::DynamicImage, CliError> {
    image::ImageReader::open(path)
        .map_err(|e| CliError::usage(format!("cannot open {what} {}: {e}", path.display())))?
        .with_guessed_format()
        .map_err(|e| CliError::usage(format!("cannot read {what} {}: {e}", path.display())))?
        .decode()
        .map_err(|e| CliError::usage(format!("cannot decode {what} {}: {e}", path.display())))
}

/// Reads an 8-bit colour image (PNG or JPEG; grey images are expanded to RGB).
pub(crate) fn read_rgb(path: &Path) -> Result<RgbImage, CliError> {
    Ok(decode(path, "image")?.into_rgb8())
}

/// Writes an 8-bit grey PNG.
pub(crate) fn write_gray_png(path: &Path, img: &GrayImage) -> Result<(), CliError> {
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))
}

/// A box given on the command line.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxArg(pub(crate) grasp::grabcut::Rect);

/// Parses `X,Y,W,H` (non-negative integers).
pub(crate) fn parse_box(s: &str) -> Result<BoxArg, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(format!("expected X,Y,W,H (four integers), got {s:?}"));
    }
    let mut v = [0u32; 4];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p.parse().map_err(|_| {
            if p.starts_with('-') {
                format!(
                    "{p:?} in box {s:?} is negative: X,Y,W,H are pixel counts from 0 \
                     (a box reaching past the edge is clipped, so start it at 0)"
                )
            } else {
                format!("{p:?} in box {s:?} is not a non-negative integer")
            }
        })?;
    }
    Ok(BoxArg(grasp::grabcut::Rect::new(v[0], v[1], v[2], v[3])))
}

/// Reads a 16-bit single-channel depth PNG.
pub(crate) fn read_depth16(
    path: &Path,
) -> Result<image::ImageBuffer<image::Luma<u16>, Vec<u16>>, CliError> {
    let img = decode(path, "depth image")?;
    match img {
        image::DynamicImage::ImageLuma16(d) => Ok(d),
        other => Err(CliError::usage(format!(
            "depth image {} must be 16-bit single-channel, it is {:?}",
            path.display(),
            other.color()
        ))),
    }
}
