//! The support plane under the target, found in the depth image alone.
//!
//! A target on a table is told from the table not by its distance to the camera
//! (the table's own depth spans a range) but by standing out of the table's
//! plane. Under a pinhole camera a plane `n . X = c` has inverse depth linear in
//! the pixel: `X = z ((u - cx)/fx, (v - cy)/fy, 1)` gives
//! `1/z = (n . ray(u, v)) / c = a u + b v + d`. So the plane is fitted to
//! `(u, v, 1/z)` without knowing the intrinsics: RANSAC over the valid depth
//! pixels in a ring around the box (the target is inside the box; what holds it
//! shows around it), then least squares on the inliers. The depth feature is then
//! `z_plane(u, v) - z`: how far the surface stands in front of the plane along
//! the ray (0 on the table, positive on the target, negative beyond the table).

use crate::rng::SplitMix64;
use crate::segment::Rect;

/// Inverse depth `1/z = a u + b v + d` of a plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Plane {
    a: f64,
    b: f64,
    d: f64,
}

impl Plane {
    /// The plane's depth at pixel `(u, v)`, if it is in front of the camera there.
    #[inline]
    pub(crate) fn depth_at(&self, u: f64, v: f64) -> Option<f64> {
        let inv = self.a * u + self.b * v + self.d;
        (inv > 1e-9).then(|| 1.0 / inv)
    }
}

/// Whether a point is an inlier: within 1 cm + 1 % of the plane's depth.
fn inlier(p: &Plane, u: f64, v: f64, z: f64) -> bool {
    p.depth_at(u, v)
        .is_some_and(|zp| (zp - z).abs() <= 0.01 + 0.01 * z)
}

/// Solves the 3x3 system `m x = r` (Cramer's rule); `None` if singular.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    if !d.is_finite() || d.abs() < 1e-18 {
        return None;
    }
    let mut x = [0.0; 3];
    for (c, xc) in x.iter_mut().enumerate() {
        let mut mc = m;
        for row in 0..3 {
            mc[row][c] = r[row];
        }
        *xc = det(mc) / d;
    }
    Some(x)
}

/// Least-squares plane through points `(u, v, 1/z)`.
fn least_squares(pts: &[(f64, f64, f64)]) -> Option<Plane> {
    // Normal equations of [u v 1] x = 1/z, centred for conditioning.
    let n = pts.len() as f64;
    let (mu, mv) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mu, mv) = (mu / n, mv / n);
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for &(u, v, z) in pts {
        let row = [u - mu, v - mv, 1.0];
        let y = 1.0 / z;
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            r[i] += row[i] * y;
        }
    }
    let [a, b, c] = solve3(m, r)?;
    Some(Plane {
        a,
        b,
        d: c - a * mu - b * mv,
    })
}

/// The box grown by half its size on every side (at least 8 pixels), clipped to
/// the image: where the support plane is fitted, and where it is trusted.
pub(crate) fn neighbourhood(bbox: Rect, width: u32, height: u32) -> Rect {
    let margin_x = (bbox.width / 2).max(8);
    let margin_y = (bbox.height / 2).max(8);
    let x0 = bbox.x.saturating_sub(margin_x);
    let y0 = bbox.y.saturating_sub(margin_y);
    let x1 = (bbox.x + bbox.width + margin_x).min(width);
    let y1 = (bbox.y + bbox.height + margin_y).min(height);
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}

/// Fits the support plane around `bbox` in a depth map (metres, NaN = no
/// reading). `None` when no plane holds at least a fifth of the ring's points.
pub(crate) fn fit_support_plane(
    depth: &[f32],
    width: u32,
    height: u32,
    bbox: Rect,
    seed: u64,
) -> Option<Plane> {
    let around = neighbourhood(bbox, width, height);
    let (x0, y0, x1, y1) = (
        around.x,
        around.y,
        around.x + around.width,
        around.y + around.height,
    );
    let in_box = |x: u32, y: u32| {
        x >= bbox.x && x < bbox.x + bbox.width && y >= bbox.y && y < bbox.y + bbox.height
    };
    let mut ring: Vec<(f64, f64, f64)> = Vec::new();
    for y in y0..y1 {
        for x in x0..x1 {
            let z = depth[y as usize * width as usize + x as usize];
            if !in_box(x, y) && z.is_finite() && z > 0.0 {
                ring.push((f64::from(x), f64::from(y), f64::from(z)));
            }
        }
    }
    if ring.len() < 50 {
        return None;
    }
    // At most ~20k points, taken evenly (deterministic).
    let step = ring.len().div_ceil(20_000);
    let pts: Vec<(f64, f64, f64)> = ring.into_iter().step_by(step).collect();
    let mut rng = SplitMix64::new(seed ^ 0x5EED_01A7E);
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..200 {
        let pick = |r: &mut SplitMix64| pts[(r.next_u64() % pts.len() as u64) as usize];
        let (p, q, s) = (pick(&mut rng), pick(&mut rng), pick(&mut rng));
        let m = [[p.0, p.1, 1.0], [q.0, q.1, 1.0], [s.0, s.1, 1.0]];
        let Some([a, b, d]) = solve3(m, [1.0 / p.2, 1.0 / q.2, 1.0 / s.2]) else {
            continue;
        };
        let plane = Plane { a, b, d };
        let count = pts
            .iter()
            .filter(|&&(u, v, z)| inlier(&plane, u, v, z))
            .count();
        if best.is_none_or(|(c, _)| count > c) {
            best = Some((count, plane));
        }
    }
    let (count, plane) = best?;
    if count * 5 < pts.len() || count < 30 {
        return None;
    }
    let inliers: Vec<(f64, f64, f64)> = pts
        .iter()
        .copied()
        .filter(|&(u, v, z)| inlier(&plane, u, v, z))
        .collect();
    least_squares(&inliers).or(Some(plane))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_tilted_table_under_a_box() {
        // A plane seen by a camera: 1/z = 0.0002 u + 0.001 v + 0.8 (z ~ 0.5-1.2 m),
        // with an object 5 cm closer inside the box and 30 % outliers around.
        let (w, h) = (160u32, 120u32);
        let bbox = Rect::new(60, 40, 40, 30);
        let mut depth = vec![f32::NAN; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let z = 1.0 / (0.0002 * f64::from(x) + 0.001 * f64::from(y) + 0.8);
                let i = (y * w + x) as usize;
                let inside = (60..100).contains(&x) && (40..70).contains(&y);
                depth[i] = if inside {
                    (z - 0.05) as f32
                } else if (x * 31 + y * 17) % 10 < 3 {
                    (z + 0.4) as f32
                } else {
                    z as f32
                };
            }
        }
        let p = fit_support_plane(&depth, w, h, bbox, 1).unwrap();
        let z = p.depth_at(80.0, 55.0).unwrap();
        let truth = 1.0 / (0.0002 * 80.0 + 0.001 * 55.0 + 0.8);
        assert!((z - truth).abs() < 1e-6, "{z} vs {truth}");
        assert!(fit_support_plane(&vec![f32::NAN; (w * h) as usize], w, h, bbox, 1).is_none());
    }
}
