//! `locate`: colour + depth + the operator's box -> the grasp point.
//!
//! The paper's chain, stage by stage, on the region around the box (the box
//! grown by its own size on every side): bilateral filter -> GrabCut (RGB-D: the
//! depth feature separates a target coloured like its table) -> the segmented
//! image (background black) grey-scaled -> the iterative histogram threshold
//! (Eq. 9-11) -> the largest connected component -> its moments and centroid
//! pixel (Eq. 12). Then, instead of the depth at that pixel (the paper's plain
//! method, also reported), the target's 3-D centroid, height and yaw from all
//! its depth points ([`crate::geometry`]).

use std::time::Instant;

use binarize::{Connectivity, Histogram, Moments, iterative_level, largest_component, threshold};
use grabcut::{Depth, GrabCutParams, Init, Rect, bilateral_filter, grabcut};
use image::{GrayImage, Rgb, RgbImage};
use nalgebra::{Point2, Point3};

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::geometry::{self, GeometryParams, TargetGeometry};
use crate::render::DepthImage;

/// Settings of [`locate`]; start from `Default`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LocateParams {
    /// Bilateral filter `(diameter, sigma_colour, sigma_space)`, OpenCV's
    /// meaning; `None` skips the filter. Default `(5, 25, 5)`.
    pub filter: Option<(i32, f64, f64)>,
    /// GrabCut settings (5 iterations at most by default).
    pub grabcut: GrabCutParams,
    /// Give GrabCut the depth image (RGB-D); on by default.
    pub depth_in_segmentation: bool,
    /// The 3-D estimate's settings.
    pub geometry: GeometryParams,
}

impl Default for LocateParams {
    fn default() -> Self {
        Self {
            filter: Some((5, 25.0, 5.0)),
            grabcut: GrabCutParams::default().with_max_iterations(5),
            depth_in_segmentation: true,
            geometry: GeometryParams::default(),
        }
    }
}

/// Seconds spent in each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Bilateral filter.
    pub filter: f64,
    /// GrabCut.
    pub grabcut: f64,
    /// Grey-scale, threshold, components, moments.
    pub binarize: f64,
    /// The 3-D estimate.
    pub geometry: f64,
}

/// What [`locate`] found.
#[derive(Debug, Clone)]
pub struct Located {
    /// The mask centroid `(u, v)`, pixels.
    pub pixel: Point2<f64>,
    /// The grasp point E (the target's estimated volumetric centroid), camera frame.
    pub camera_xyz: Point3<f64>,
    /// E in the base frame.
    pub base_xyz: Point3<f64>,
    /// The target's solid: height d, footprint, yaw, support plane.
    pub geometry: TargetGeometry,
    /// The paper's plain grasp point (depth at the centroid pixel), base frame.
    pub plain_base_xyz: Option<Point3<f64>>,
    /// The paper's threshold T (real valued).
    pub threshold: f64,
    /// Pixels of the final mask.
    pub mask_pixels: usize,
    /// The filtered colour image.
    pub filtered: RgbImage,
    /// GrabCut's mask (255 target).
    pub segmentation: GrayImage,
    /// The binary image after thresholding and the largest component.
    pub mask: GrayImage,
    /// Stage timings.
    pub times: StageTimes,
}

/// The part of the image GrabCut sees: the box grown by its own size on every
/// side (at least 32 pixels), clipped to the image. Its background model then
/// describes the target's surroundings rather than the whole frame, and the
/// work scales with the box, not the image.
fn region_of_interest(rect: Rect, w: u32, h: u32) -> Rect {
    let (gx, gy) = (rect.width.max(32), rect.height.max(32));
    let x0 = rect.x.saturating_sub(gx);
    let y0 = rect.y.saturating_sub(gy);
    let x1 = (rect.x + rect.width + gx).min(w);
    let y1 = (rect.y + rect.height + gy).min(h);
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}

/// Locates the target in `rect` (module docs).
///
/// # Errors
/// [`Error::Camera`] for an invalid camera; [`Error::Segmentation`] with
/// `ImageTooLarge` above `params.grabcut.max_pixels`; [`Error::SizeMismatch`] when the
/// colour image, the depth image and the camera differ in size; from GrabCut:
/// an empty box, a box outside the image, a box leaving no background
/// ([`Error::Segmentation`]); [`Error::NoTarget`] when nothing survives the
/// threshold; [`Error::NoDepth`] when the target has no depth reading.
pub fn locate(
    color: &RgbImage,
    depth: &DepthImage,
    camera: &Camera,
    rect: Rect,
    params: &LocateParams,
) -> Result<Located> {
    camera.check()?;
    let size = |what, (w, h): (u32, u32)| {
        if (w, h) == (camera.width, camera.height) {
            Ok(())
        } else {
            Err(Error::SizeMismatch {
                what,
                found_w: w,
                found_h: h,
                want_w: camera.width,
                want_h: camera.height,
            })
        }
    };
    let pixels = u64::from(camera.width) * u64::from(camera.height);
    if pixels > params.grabcut.max_pixels {
        return Err(Error::Segmentation(grabcut::Error::ImageTooLarge {
            width: camera.width,
            height: camera.height,
            limit: params.grabcut.max_pixels,
        }));
    }
    size("the colour image", color.dimensions())?;
    size("the depth image", depth.dimensions())?;
    let rect = rect.clip(camera.width, camera.height)?;
    let roi = region_of_interest(rect, camera.width, camera.height);
    let mut times = StageTimes::default();
    let t = Instant::now();
    let crop_rgb = image::imageops::crop_imm(color, roi.x, roi.y, roi.width, roi.height).to_image();
    let crop_filtered = match params.filter {
        Some((d, sc, ss)) => bilateral_filter(&crop_rgb, d, sc, ss)?,
        None => crop_rgb,
    };
    let mut filtered = color.clone();
    image::imageops::replace(
        &mut filtered,
        &crop_filtered,
        i64::from(roi.x),
        i64::from(roi.y),
    );
    times.filter = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let crop_depth =
        image::imageops::crop_imm(depth, roi.x, roi.y, roi.width, roi.height).to_image();
    let d = params.depth_in_segmentation.then_some(Depth {
        image: &crop_depth,
        scale: camera.depth_scale,
    });
    let inner = Rect::new(rect.x - roi.x, rect.y - roi.y, rect.width, rect.height);
    let seg = grabcut(&crop_filtered, d, Init::Rect(inner), &params.grabcut)?;
    let mut segmentation = GrayImage::new(camera.width, camera.height);
    image::imageops::replace(
        &mut segmentation,
        &seg.mask(),
        i64::from(roi.x),
        i64::from(roi.y),
    );
    times.grabcut = t.elapsed().as_secs_f64();
    let t = Instant::now();
    // The segmented image, full size as in the paper (its histogram counts the
    // black background): the filtered colours on the target, black elsewhere.
    let segmented = RgbImage::from_fn(filtered.width(), filtered.height(), |x, y| {
        if segmentation.get_pixel(x, y).0[0] > 0 {
            *filtered.get_pixel(x, y)
        } else {
            Rgb([0, 0, 0])
        }
    });
    let grey = binarize::to_gray(&segmented);
    // The histogram of a non-empty image is never empty.
    let level = iterative_level(&Histogram::from_image(&grey))
        .map_err(|e| Error::NoTarget(e.to_string()))?;
    let binary = threshold(&grey, level.level);
    let mask = largest_component(&binary, Connectivity::Eight);
    let moments = Moments::from_mask(&mask);
    let pixel = moments.centroid().ok_or_else(|| {
        Error::NoTarget(format!(
            "no pixel above the threshold {:.1}",
            level.threshold
        ))
    })?;
    times.binarize = t.elapsed().as_secs_f64();
    let t = Instant::now();
    // The support is searched in the box grown by half its size (at least 20 px).
    let (gx, gy) = ((rect.width / 2).max(20), (rect.height / 2).max(20));
    let ring = (
        rect.x.saturating_sub(gx),
        rect.y.saturating_sub(gy),
        rect.x + rect.width + gx,
        rect.y + rect.height + gy,
    );
    // The depth points come from GrabCut's own mask (its largest component): the
    // threshold keeps the brighter part of the target only, and the shaded side
    // it drops is exactly what the 3-D estimate needs.
    let solid = largest_component(&segmentation, Connectivity::Eight);
    let geometry = geometry::estimate(camera, depth, &solid, ring, &params.geometry)?;
    let plain_base_xyz = geometry::plain_point(camera, depth, pixel.x, pixel.y);
    times.geometry = t.elapsed().as_secs_f64();
    let base_xyz = geometry.centroid;
    let camera_xyz = camera.base_from_camera.inverse() * base_xyz;
    Ok(Located {
        pixel,
        camera_xyz,
        base_xyz,
        geometry,
        plain_base_xyz,
        threshold: level.threshold,
        mask_pixels: mask.pixels().filter(|p| p.0[0] > 0).count(),
        filtered,
        segmentation,
        mask,
        times,
    })
}
