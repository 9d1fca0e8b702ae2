//! From the target's mask and the depth image to its 3-D centroid, height,
//! footprint and grasp yaw: the step where the paper's method (the mask
//! centroid's pixel and the depth there) is replaced by an estimate of the
//! whole object, hidden half included.
//!
//! Method and assumptions:
//! 1. The target's points: the mask eroded by a few pixels (depth sensors put
//!    flying pixels and holes on silhouettes), each pixel's depth the median of
//!    its 5x5 neighbourhood within the mask (noise would bias the extreme
//!    percentiles used below), back-projected and moved into the base frame;
//!    of these, the largest cluster of points joined by neighbouring pixels less
//!    than 1.5 cm apart (what the mask took in of an occluder in front or an
//!    object behind is cut off by its depth step).
//! 2. The support plane: RANSAC over the depth points in a ring around the box
//!    (outside the dilated mask), keeping only planes within 30 degrees of
//!    horizontal (the base frame is z up; see [`GeometryParams::up`] when it is
//!    not known), refined by least squares on the inliers. Without enough ring
//!    points, a horizontal plane under the target's lowest points.
//! 3. The target stands on that plane: its height d is the 99th percentile of
//!    its points' heights above the plane, and its centroid lies d / 2 above it.
//! 4. Horizontally, in the plane's coordinates `v` (away from the camera) and
//!    `l` (across the view): the visible points give the lateral extent
//!    `[l_lo, l_hi]` (0.2 % / 99.8 % quantiles, widened by the pixels the
//!    erosion took off) and the near side `v_front`. The
//!    hidden back is not seen. The footprint is assumed as deep as it is wide
//!    (true of cylinders, spheres and square boxes), or as deep as the visible
//!    points reach if further; but if a flat top face is seen whole (points
//!    within 4 mm of the top spanning the width) and its depth differs from the
//!    width by more than -30 % / +40 %, its far edge is taken as the back.
//!    Centre: `l = (l_lo + l_hi) / 2`, `v = v_front + depth / 2`.
//! 5. Yaw: the principal axes of the footprint of the top part of the points
//!    (the top face is the most completely seen); the jaws close along the minor
//!    axis, across the narrow side.

use image::GrayImage;
use nalgebra::{Matrix2, Point3, Vector3};

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::render::{DepthImage, hash01};

/// The quantile taken as an extreme of the (median-filtered) points.
const EXTREME: f64 = 0.002;

/// A plane: a point on it and its unit normal (pointing up, towards the camera).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane, base frame.
    pub point: Point3<f64>,
    /// Unit normal.
    pub normal: Vector3<f64>,
}

impl Plane {
    /// Signed distance of `p` above the plane.
    #[must_use]
    pub fn height_of(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&(p - self.point))
    }
}

/// The target's estimated solid.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetGeometry {
    /// Volumetric centroid, base frame.
    pub centroid: Point3<f64>,
    /// Height above the support, metres.
    pub height: f64,
    /// Half sizes of the footprint along the yaw axis and across it, metres.
    pub footprint: (f64, f64),
    /// Direction (about base z) the jaws close along: the footprint's minor
    /// axis, in `(-pi/2, pi/2]`.
    pub yaw: f64,
    /// The support plane.
    pub support: Plane,
    /// Whether the support was fitted (false: assumed horizontal under the target).
    pub support_fitted: bool,
    /// Target points used.
    pub points: usize,
}

/// Tunables of the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryParams {
    /// Pixels eroded off the mask before taking depth (2).
    pub erode: u32,
    /// RANSAC inlier distance, metres (0.005).
    pub plane_tolerance: f64,
    /// Points closer than this to the support are not the target's, metres (0.005).
    pub min_height: f64,
    /// The base frame's up direction, which the support's normal must be within
    /// 30 degrees of: base z by default. `None` when the base frame is not known
    /// to be level (e.g. no camera-to-base transform): the ring's dominant plane
    /// is taken, and without one, a plane facing the camera's up (-y).
    pub up: Option<Vector3<f64>>,
}

impl Default for GeometryParams {
    fn default() -> Self {
        Self {
            erode: 2,
            plane_tolerance: 0.005,
            min_height: 0.005,
            up: Some(Vector3::z()),
        }
    }
}

/// The depth reading at `(u, v)` in metres, if any.
pub(crate) fn depth_at(depth: &DepthImage, scale: f64, u: u32, v: u32) -> Option<f64> {
    let d = depth.get_pixel(u, v).0[0];
    (d > 0).then(|| f64::from(d) * scale)
}

/// A base-frame point from pixel `(u, v)` and its depth.
pub(crate) fn base_point(cam: &Camera, u: u32, v: u32, z: f64) -> Point3<f64> {
    cam.base_from_camera * cam.back_project(f64::from(u), f64::from(v), z)
}

/// `mask` shrunk (r > 0) by `r` pixels with a square structuring element.
pub(crate) fn erode(mask: &GrayImage, r: u32) -> GrayImage {
    morph(mask, r, true)
}

/// `mask` grown by `r` pixels.
pub(crate) fn dilate(mask: &GrayImage, r: u32) -> GrayImage {
    morph(mask, r, false)
}

/// The mask's bounding box `(x0, y0, x1, y1)`, inclusive; `None` if it is empty.
fn mask_bbox(mask: &GrayImage) -> Option<(u32, u32, u32, u32)> {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 0 {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
    }
    (x0 != u32::MAX).then_some((x0, y0, x1, y1))
}

fn morph(mask: &GrayImage, r: u32, shrink: bool) -> GrayImage {
    let (w, h) = mask.dimensions();
    let mut out = GrayImage::new(w, h);
    // Only the mask's bounding box, grown by r, can change.
    let Some((x0, y0, x1, y1)) = mask_bbox(mask) else {
        return out;
    };
    let (x0, y0) = (x0.saturating_sub(r), y0.saturating_sub(r));
    let (x1, y1) = ((x1 + r).min(w - 1), (y1 + r).min(h - 1));
    let (bw, bh) = ((x1 - x0 + 1) as usize, (y1 - y0 + 1) as usize);
    let r = r as i64;
    let on = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(w)
            && y < i64::from(h)
            && mask.get_pixel(x as u32, y as u32).0[0] > 0
    };
    // Separable: a square element is a row segment then a column segment.
    let mut rows = vec![false; bw * bh];
    for y in 0..bh {
        for x in 0..bw {
            let (gx, gy) = (i64::from(x0) + x as i64, i64::from(y0) + y as i64);
            let mut it = (-r..=r).map(|k| on(gx + k, gy));
            rows[y * bw + x] = if shrink { it.all(|b| b) } else { it.any(|b| b) };
        }
    }
    // Outside the grown box a row result is false (no mask pixel within r).
    let row_at = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < bw
            && (y as usize) < bh
            && rows[y as usize * bw + x as usize]
    };
    for y in 0..bh {
        for x in 0..bw {
            let mut it = (-r..=r).map(|k| row_at(x as i64, y as i64 + k));
            let b = if shrink { it.all(|b| b) } else { it.any(|b| b) };
            if b {
                out.put_pixel(x0 + x as u32, y0 + y as u32, image::Luma([255]));
            }
        }
    }
    out
}

/// The largest set of points joined through 8-neighbour pixels whose points are
/// within [`CLUSTER_GAP`] of each other: the target's own surface, without
/// slivers of what stands in front of or behind it that the mask took in.
fn largest_cluster(grid: &[Option<Point3<f64>>], w: u32, h: u32) -> Vec<Point3<f64>> {
    let mut seen = vec![false; grid.len()];
    let mut best: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..grid.len() {
        if grid[seed].is_none() || seen[seed] {
            continue;
        }
        let mut members = vec![seed];
        seen[seed] = true;
        stack.push(seed);
        while let Some(i) = stack.pop() {
            let p = grid[i].expect("labelled pixels have points");
            let (x, y) = ((i as u32 % w) as i64, (i as u32 / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                        continue;
                    }
                    let j = (ny * i64::from(w) + nx) as usize;
                    if !seen[j]
                        && let Some(q) = grid[j]
                        && (q - p).norm() < CLUSTER_GAP
                    {
                        seen[j] = true;
                        members.push(j);
                        stack.push(j);
                    }
                }
            }
        }
        if members.len() > best.len() {
            best = members;
        }
    }
    best.sort_unstable();
    best.into_iter().filter_map(|i| grid[i]).collect()
}

/// Largest distance between the points of neighbouring pixels of one surface, metres.
const CLUSTER_GAP: f64 = 0.015;

/// Points within this of the top belong to a flat top face, metres.
const TOP_BAND: f64 = 0.004;

/// The far edge (along `vdir`) of a flat top face, if the top points form one:
/// at least 50 of them spanning 85 % of the visible width.
fn top_face_depth(
    top: &[&Point3<f64>],
    rel: &dyn Fn(&Point3<f64>) -> Vector3<f64>,
    vdir: &Vector3<f64>,
    ldir: &Vector3<f64>,
    width: f64,
) -> Option<f64> {
    if top.len() < 50 {
        return None;
    }
    let mut ls: Vec<f64> = top.iter().map(|p| ldir.dot(&rel(p))).collect();
    let spread = quantile(&mut ls, 1.0 - EXTREME) - quantile(&mut ls, EXTREME);
    if spread < 0.85 * width {
        return None;
    }
    let mut vs: Vec<f64> = top.iter().map(|p| vdir.dot(&rel(p))).collect();
    Some(quantile(&mut vs, 1.0 - EXTREME))
}

/// The `q`-quantile (0..=1) of `v` (sorted in place).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

/// RANSAC plane through `pts` with normal within 30 degrees of `up` (if given), refined
/// on its inliers; `None` without a plane holding a quarter of the points.
pub(crate) fn fit_support(
    pts: &[Point3<f64>],
    tol: f64,
    towards: &Point3<f64>,
    up: Option<Vector3<f64>>,
) -> Option<Plane> {
    if pts.len() < 30 {
        return None;
    }
    let mut best: Option<(usize, Plane)> = None;
    for k in 0..200u64 {
        // Deterministic draws: a hash of (trial, corner).
        let pick =
            |c: u64| pts[((hash01(0x5EED, k, c) * pts.len() as f64) as usize).min(pts.len() - 1)];
        let (a, b, c) = (pick(0), pick(1), pick(2));
        let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-12) else {
            continue;
        };
        if up.is_some_and(|u| n.dot(&u).abs() < 30f64.to_radians().cos()) {
            continue;
        }
        let plane = Plane {
            point: a,
            normal: n,
        };
        let inliers = pts
            .iter()
            .filter(|p| plane.height_of(p).abs() < tol)
            .count();
        if best.as_ref().is_none_or(|(k, _)| inliers > *k) {
            best = Some((inliers, plane));
        }
    }
    let (count, plane) = best?;
    if count * 4 < pts.len() {
        return None;
    }
    // Least squares on the inliers: the normal is the covariance's smallest eigenvector.
    let inl: Vec<Point3<f64>> = pts
        .iter()
        .filter(|p| plane.height_of(p).abs() < tol)
        .copied()
        .collect();
    let mean = inl.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / inl.len() as f64;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in &inl {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let k = eig.eigenvalues.imin();
    let mut n: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
    if n.dot(&(towards.coords - mean)) < 0.0 {
        n = -n;
    }
    Some(Plane {
        point: Point3::from(mean),
        normal: n,
    })
}

/// Estimates the target's solid from its mask (module docs). `ring` is the
/// pixel rectangle `(x0, y0, x1, y1)` (exclusive ends) searched for the support.
///
/// # Errors
/// [`Error::SizeMismatch`] when the mask or the depth image is not the
/// camera's size; [`Error::NoDepth`] when no mask pixel has a depth reading;
/// [`Error::NoTarget`] when no target point stands above the support.
pub fn estimate(
    cam: &Camera,
    depth: &DepthImage,
    mask: &GrayImage,
    ring: (u32, u32, u32, u32),
    params: &GeometryParams,
) -> Result<TargetGeometry> {
    for (what, (fw, fh)) in [
        ("the mask", mask.dimensions()),
        ("the depth image", depth.dimensions()),
    ] {
        if (fw, fh) != (cam.width, cam.height) {
            return Err(Error::SizeMismatch {
                what,
                found_w: fw,
                found_h: fh,
                want_w: cam.width,
                want_h: cam.height,
            });
        }
    }
    let (w, h) = mask.dimensions();
    let scale = cam.depth_scale;
    // Each mask pixel's depth is the median of the readings in its 5x5
    // neighbourhood within the mask: sensor noise (a few mm at 1 m) would
    // otherwise push the extreme percentiles below outwards by ~2 sigma.
    let collect = |m: &GrayImage| -> Vec<Point3<f64>> {
        // A grid of the mask's bounding box only: the clustering needs pixel
        // neighbours, not the whole frame.
        let Some((bx, by, bx1, by1)) = mask_bbox(m) else {
            return Vec::new();
        };
        let (gw, gh) = (bx1 - bx + 1, by1 - by + 1);
        let mut grid: Vec<Option<Point3<f64>>> = vec![None; (gw * gh) as usize];
        let mut window = Vec::with_capacity(25);
        for (v, u) in (by..=by1).flat_map(|v| (bx..=bx1).map(move |u| (v, u))) {
            if m.get_pixel(u, v).0[0] == 0 || depth_at(depth, scale, u, v).is_none() {
                continue;
            }
            window.clear();
            for dv in -2i64..=2 {
                for du in -2i64..=2 {
                    let (x, y) = (i64::from(u) + du, i64::from(v) + dv);
                    if x >= 0
                        && y >= 0
                        && x < i64::from(w)
                        && y < i64::from(h)
                        && m.get_pixel(x as u32, y as u32).0[0] > 0
                        && let Some(z) = depth_at(depth, scale, x as u32, y as u32)
                    {
                        window.push(z);
                    }
                }
            }
            let z = quantile(&mut window, 0.5);
            grid[((v - by) * gw + (u - bx)) as usize] = Some(base_point(cam, u, v, z));
        }
        largest_cluster(&grid, gw, gh)
    };
    let mut pts = collect(&erode(mask, params.erode));
    if pts.len() < 20 {
        pts = collect(mask);
    }
    if pts.is_empty() {
        return Err(Error::NoDepth {
            pixels: mask.pixels().filter(|p| p.0[0] > 0).count(),
        });
    }
    // The support, from the ring around the box outside the dilated mask.
    let grown = dilate(mask, 4);
    let mut ring_pts = Vec::new();
    let (x0, y0, x1, y1) = ring;
    for v in y0..y1.min(h) {
        for u in x0..x1.min(w) {
            if grown.get_pixel(u, v).0[0] == 0
                && let Some(z) = depth_at(depth, scale, u, v)
            {
                ring_pts.push(base_point(cam, u, v, z));
            }
        }
    }
    let eye = cam.centre_in_base();
    let fitted = fit_support(&ring_pts, params.plane_tolerance, &eye, params.up);
    let support = fitted.unwrap_or_else(|| {
        let up = params
            .up
            .unwrap_or_else(|| cam.base_from_camera.rotation * -Vector3::y())
            .normalize();
        let mut hs: Vec<f64> = pts.iter().map(|p| up.dot(&p.coords)).collect();
        let low = quantile(&mut hs, 0.01);
        Plane {
            point: Point3::from(pts[0].coords + up * (low - up.dot(&pts[0].coords))),
            normal: up,
        }
    });
    let n = support.normal;
    let above: Vec<Point3<f64>> = pts
        .iter()
        .filter(|p| support.height_of(p) > params.min_height)
        .copied()
        .collect();
    if above.is_empty() {
        return Err(Error::NoTarget(
            "no masked depth point stands above the support plane".into(),
        ));
    }
    let mut hs: Vec<f64> = above.iter().map(|p| support.height_of(p)).collect();
    let height = quantile(&mut hs, 0.99);
    // In-plane axes: v away from the camera, l across the view.
    let mean = above.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / above.len() as f64;
    let away = mean - eye.coords;
    let vdir = (away - n * n.dot(&away))
        .try_normalize(1e-9)
        .unwrap_or_else(|| n.cross(&Vector3::x()).normalize());
    let ldir = n.cross(&vdir);
    let rel = |p: &Point3<f64>| p - support.point;
    let mut vs: Vec<f64> = above.iter().map(|p| vdir.dot(&rel(p))).collect();
    let mut ls: Vec<f64> = above.iter().map(|p| ldir.dot(&rel(p))).collect();
    let (l_lo, l_hi) = (quantile(&mut ls, EXTREME), quantile(&mut ls, 1.0 - EXTREME));
    let (v_front, v_back) = (quantile(&mut vs, EXTREME), quantile(&mut vs, 1.0 - EXTREME));
    // The erosion took `erode` pixels off each silhouette side: put them back
    // (metres per pixel at the target's distance).
    let cam_z = (cam.base_from_camera.inverse() * Point3::from(mean)).z;
    let eroded = f64::from(params.erode) * cam_z / cam.fx.min(cam.fy);
    let width = l_hi - l_lo + 2.0 * eroded;
    // A flat top seen whole (its points span the full width) shows the depth
    // itself; otherwise the footprint is taken as deep as it is wide.
    let top_face: Vec<&Point3<f64>> = above
        .iter()
        .filter(|p| support.height_of(p) > height - TOP_BAND)
        .collect();
    let square = width.max(v_back - v_front + eroded);
    // The top face's own depth is trusted only when it clearly says the footprint
    // is not square (the square rule is the better estimate otherwise: the far
    // rim is a silhouette, eroded and noisy).
    let deep = match top_face_depth(&top_face, &rel, &vdir, &ldir, width - 2.0 * eroded) {
        Some(top_back) => {
            let d = top_back - v_front + eroded;
            if d < 0.7 * width || d > 1.4 * width {
                d
            } else {
                square
            }
        }
        None => square,
    };
    let centroid = support.point
        + vdir * (v_front + 0.5 * deep)
        + ldir * (0.5 * (l_lo + l_hi))
        + n * (0.5 * height);
    // Yaw from the footprint of the top part.
    let top: Vec<&Point3<f64>> = above
        .iter()
        .filter(|p| support.height_of(p) > 0.7 * height)
        .collect();
    let use_pts: Vec<&Point3<f64>> = if top.len() >= 10 {
        top
    } else {
        above.iter().collect()
    };
    let c2 = use_pts.iter().fold((0.0, 0.0), |s, p| {
        let r = rel(p);
        (s.0 + vdir.dot(&r), s.1 + ldir.dot(&r))
    });
    let m = use_pts.len() as f64;
    let (cv, cl) = (c2.0 / m, c2.1 / m);
    let mut cov = Matrix2::zeros();
    for p in &use_pts {
        let r = rel(p);
        let d = nalgebra::Vector2::new(vdir.dot(&r) - cv, ldir.dot(&r) - cl);
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let minor = eig.eigenvectors.column(eig.eigenvalues.imin()).into_owned();
    let jaw = vdir * minor.x + ldir * minor.y;
    let mut yaw = jaw.y.atan2(jaw.x);
    if yaw <= -std::f64::consts::FRAC_PI_2 {
        yaw += std::f64::consts::PI;
    } else if yaw > std::f64::consts::FRAC_PI_2 {
        yaw -= std::f64::consts::PI;
    }
    Ok(TargetGeometry {
        centroid,
        height,
        footprint: (0.5 * deep.min(width), 0.5 * deep.max(width)),
        yaw,
        support,
        support_fitted: fitted.is_some(),
        points: above.len(),
    })
}

/// The paper's plain grasp point: the depth at the mask centroid's pixel (the
/// median of the valid readings in a 5x5 window), back-projected. `None`
/// without a reading there.
#[must_use]
pub fn plain_point(cam: &Camera, depth: &DepthImage, u: f64, v: f64) -> Option<Point3<f64>> {
    let (w, h) = depth.dimensions();
    let (cu, cv) = (u.round() as i64, v.round() as i64);
    let mut zs = Vec::new();
    for dv in -2..=2 {
        for du in -2..=2 {
            let (x, y) = (cu + du, cv + dv);
            if x >= 0
                && y >= 0
                && x < i64::from(w)
                && y < i64::from(h)
                && let Some(z) = depth_at(depth, cam.depth_scale, x as u32, y as u32)
            {
                zs.push(z);
            }
        }
    }
    if zs.is_empty() {
        return None;
    }
    let z = quantile(&mut zs, 0.5);
    Some(cam.base_from_camera * cam.back_project(u, v, z))
}
