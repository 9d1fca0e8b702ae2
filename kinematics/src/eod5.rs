//! The paper's 5-DOF arm (waist yaw; big-arm, middle-arm, small-arm pitch; wrist
//! roll) and its closed-form IK for a position plus an approach direction.
//!
//! Geometry (standard DH, `../shared/DESIGN.md`): d1 = 0.40, a2 = 0.65, a3 = 0.70,
//! d5 = 0.35 m, alpha1 = alpha4 = -90 deg. With r the radial and u the up
//! direction of the arm's vertical plane (at azimuth q1), the small-arm joint sits
//! at `(0, 0, d1) + a2 (cos q2 r - sin q2 u) + a3 (cos(q2+q3) r - sin(q2+q3) u)`,
//! and the tool axis (the approach) is `-sin T r - cos T u` with
//! `T = q2 + q3 + q4`; the tool point is d5 along it. The wrist roll q5 turns
//! about the approach and moves neither: for a position + approach target it is
//! free (taken from the seed).
//!
//! Inversion: wrist point `w = p - d5 a`; `q1 = atan2(w_y, w_x)` or that + pi (the
//! arm reaching over its back); the approach must lie in that plane; a two-link
//! planar solve gives (q2, q3), elbow up and down; `T = atan2(-a_r, -a_u)` gives q4.

use nalgebra::Vector3;

use crate::chain::{Geometry, Joint, JointKind, SerialChain};

const D1: f64 = 0.40;
const A2: f64 = 0.65;
const A3: f64 = 0.70;
const D5: f64 = 0.35;

/// Joint limits of the eod5 model (radians).
pub const LIMITS: [(f64, f64); 5] = [
    (-2.9670597283903604, 2.9670597283903604),
    (-2.6179938779914944, 0.5235987755982988),
    (-0.17453292519943295, 2.9670597283903604),
    (-2.0943951023931953, 2.0943951023931953),
    (-std::f64::consts::PI, std::f64::consts::PI),
];

impl SerialChain {
    /// The paper's arm as a chain (the `eod5` entry of `arms.json`).
    #[must_use]
    pub fn eod5() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let names = ["waist", "big_arm", "middle_arm", "small_arm", "wrist"];
        let dh = [
            (D1, 0.0, -FRAC_PI_2),
            (0.0, A2, 0.0),
            (0.0, A3, 0.0),
            (0.0, 0.0, -FRAC_PI_2),
            (D5, 0.0, 0.0),
        ];
        let joints = names
            .iter()
            .zip(dh)
            .zip(LIMITS)
            .map(|((name, (d, a, alpha)), limits)| Joint {
                name: (*name).to_owned(),
                kind: JointKind::Revolute,
                geometry: Geometry::Dh {
                    d,
                    a,
                    alpha,
                    offset: 0.0,
                },
                limits,
            })
            .collect();
        Self::new(
            "eod5",
            joints,
            nalgebra::Isometry3::identity(),
            nalgebra::Isometry3::identity(),
        )
        .expect("the eod5 model is valid")
    }

    /// Whether this chain has the eod5 geometry (so [`eod5_ik`] applies), whatever
    /// its name and limits.
    #[must_use]
    pub fn is_eod5(&self) -> bool {
        let e = Self::eod5();
        self.dof() == 5
            && self
                .joints()
                .iter()
                .zip(e.joints())
                .all(|(a, b)| a.kind == b.kind && a.geometry == b.geometry)
            && self.has_same_mounting(&e)
    }
}

/// Wraps an angle into `[lo, hi]` by multiples of 2 pi, if possible.
fn fit_limits(a: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    let tau = std::f64::consts::TAU;
    if (lo..=hi).contains(&a) {
        return Some(a);
    }
    if !a.is_finite() || !lo.is_finite() {
        return None;
    }
    // The smallest value >= lo that differs from `a` by whole turns (no loop:
    // a huge `a` would never get there by steps of 2 pi).
    let x = lo + (a - lo).rem_euclid(tau);
    (x <= hi).then_some(x)
}

/// Every eod5 configuration within `limits` that puts the tool point at
/// `position` with its approach (tool z) along `approach`; the wrist roll is
/// `wrist`. Up to four (two waist branches, elbow up and down); empty when the
/// point is out of reach or the approach is not in a plane the arm can turn to.
///
/// ```
/// use kinematics::{eod5_ik, SerialChain};
/// use nalgebra::Vector3;
/// let arm = SerialChain::eod5();
/// let sols = eod5_ik(&Vector3::new(1.02, 0.27, 0.12), &Vector3::new(0.0, 0.0, -1.0), 0.0, &kinematics::EOD5_LIMITS);
/// assert!(!sols.is_empty());
/// for q in &sols {
///     let p = arm.fk(q)?.translation.vector;
///     assert!((p - Vector3::new(1.02, 0.27, 0.12)).norm() < 1e-12);
/// }
/// # Ok::<(), kinematics::Error>(())
/// ```
#[must_use]
pub fn eod5_ik(
    position: &Vector3<f64>,
    approach: &Vector3<f64>,
    wrist: f64,
    limits: &[(f64, f64); 5],
) -> Vec<[f64; 5]> {
    let mut out = Vec::with_capacity(4);
    let an = approach.norm();
    if an.is_nan() || an <= 1e-12 || !position.iter().all(|v| v.is_finite()) || !wrist.is_finite() {
        return out;
    }
    let a = approach / an;
    let w = position - a * D5;
    let rxy = w.x.hypot(w.y);
    let base_angles: [f64; 2] = if rxy > 1e-12 {
        let t = w.y.atan2(w.x);
        [t, t + std::f64::consts::PI]
    } else {
        // Wrist point on the waist axis: the plane is the approach's.
        let t = if a.x.hypot(a.y) > 1e-12 {
            a.y.atan2(a.x)
        } else {
            0.0
        };
        [t, t + std::f64::consts::PI]
    };
    for q1 in base_angles {
        let (s1, c1) = q1.sin_cos();
        let radial = Vector3::new(c1, s1, 0.0);
        let normal = Vector3::new(-s1, c1, 0.0);
        if a.dot(&normal).abs() > 1e-9 {
            continue; // the approach leaves this plane
        }
        let (r, h) = (w.dot(&radial), w.z - D1);
        let c3 = (r * r + h * h - A2 * A2 - A3 * A3) / (2.0 * A2 * A3);
        if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&c3) {
            continue;
        }
        let b3 = c3.clamp(-1.0, 1.0).acos();
        for b3 in [b3, -b3] {
            // Planar angles measured upwards: b2 = -q2, b3 = -q3.
            let b2 = h.atan2(r) - (A3 * b3.sin()).atan2(A2 + A3 * b3.cos());
            let (q2, q3) = (-b2, -b3);
            let big_t = (-a.dot(&radial)).atan2(-a.z);
            let q4 = big_t - q2 - q3;
            let q = [q1, q2, q3, q4, wrist];
            let fitted: Option<Vec<f64>> = q
                .iter()
                .zip(limits)
                .map(|(&v, &l)| fit_limits(v, l))
                .collect();
            if let Some(f) = fitted {
                let s = [f[0], f[1], f[2], f[3], f[4]];
                if !out
                    .iter()
                    .any(|o: &[f64; 5]| o.iter().zip(&s).all(|(x, y)| (x - y).abs() < 1e-12))
                {
                    out.push(s);
                }
            }
            if b3 == 0.0 {
                break;
            }
        }
    }
    out
}

/// The [`eod5_ik`] solution nearest to `seed` (Euclidean in joint space), with
/// the wrist roll taken from the seed (clamped to its limits).
#[must_use]
pub fn eod5_ik_nearest(
    position: &Vector3<f64>,
    approach: &Vector3<f64>,
    seed: &[f64; 5],
    limits: &[(f64, f64); 5],
) -> Option<[f64; 5]> {
    let wrist = seed[4].clamp(limits[4].0, limits[4].1);
    eod5_ik(position, approach, wrist, limits)
        .into_iter()
        .min_by(|x, y| {
            let d = |q: &[f64; 5]| {
                q.iter()
                    .zip(seed)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
            };
            d(x).total_cmp(&d(y))
        })
}
