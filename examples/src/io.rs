//! Reading and writing the files of `../shared/DESIGN.md`, with messages that
//! name the file.

use std::path::Path;

use grasp::binarize::image::{self, GrayImage, RgbImage};

use crate::cli_error::CliError;

/// Reads an 8-bit colour image (PNG or JPEG; grey images are expanded to RGB).
pub(crate) fn read_rgb(path: &Path) -> Result<RgbImage, CliError> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| CliError::usage(format!("cannot open image {}: {e}", path.display())))?
        .with_guessed_format()
        .map_err(|e| CliError::usage(format!("cannot read image {}: {e}", path.display())))?;
    let img = reader
        .decode()
        .map_err(|e| CliError::usage(format!("cannot decode image {}: {e}", path.display())))?;
    Ok(img.to_rgb8())
}

/// Writes an 8-bit grey PNG.
pub(crate) fn write_gray_png(path: &Path, img: &GrayImage) -> Result<(), CliError> {
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))
}
