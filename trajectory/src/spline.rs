//! A cubic spline of joint vectors through waypoints equally spaced in a path
//! parameter `s` in `[0, 1]`: how a Cartesian line's IK waypoints become a
//! smooth joint path with continuous first and second derivatives.
//!
//! Unknowns are the slopes `m_k = dq/ds` at the waypoints. With spacing `h`,
//! C2 continuity at the interior waypoints gives the tridiagonal system
//! `m_{k-1} + 4 m_k + m_{k+1} = 3 (q_{k+1} - q_{k-1}) / h` (k = 1..N-2), with the
//! end slopes fixed by one-sided second-order differences
//! `m_0 = (-3 q_0 + 4 q_1 - q_2) / (2h)`. The matrix is symmetric positive
//! definite (diagonally dominant), so faer's Cholesky solves it for all joints
//! at once (one right-hand side per joint). Between waypoints the spline is the
//! cubic Hermite interpolant of the values and slopes.

use faer::Mat;
use faer::linalg::solvers::Solve;

use crate::error::{Error, Result};

/// A C2 cubic spline `q(s)`, `s` in `[0, 1]`, through equally spaced waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpline {
    dof: usize,
    /// Waypoints, `points * dof` row-major.
    values: Vec<f64>,
    /// Slopes `dq/ds` at the waypoints, same layout.
    slopes: Vec<f64>,
}

impl JointSpline {
    /// The spline through `waypoints` (each of `dof` values), the first at
    /// `s = 0` and the last at `s = 1`. Two waypoints give the straight joint line.
    ///
    /// ```
    /// use trajectory::JointSpline;
    /// let w: Vec<Vec<f64>> = (0..5).map(|k| vec![(k as f64 / 4.0).powi(2)]).collect();
    /// let sp = JointSpline::through(&w)?;
    /// let (q, dq, _) = sp.eval(0.5);
    /// assert!((q[0] - 0.25).abs() < 1e-12 && (dq[0] - 1.0).abs() < 1e-12);
    /// # Ok::<(), trajectory::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for fewer than two waypoints, waypoints of different
    /// lengths or non-finite values.
    pub fn through(waypoints: &[Vec<f64>]) -> Result<Self> {
        let n_pts = waypoints.len();
        if n_pts < 2 {
            return Err(Error::InvalidInput(format!(
                "a spline needs at least 2 waypoints, got {n_pts}"
            )));
        }
        let dof = waypoints[0].len();
        if waypoints.iter().any(|w| w.len() != dof) {
            return Err(Error::InvalidInput("waypoints of different lengths".into()));
        }
        if waypoints.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::InvalidInput("a waypoint is not finite".into()));
        }
        let values: Vec<f64> = waypoints.iter().flatten().copied().collect();
        let y = |k: usize, j: usize| values[k * dof + j];
        let h = 1.0 / (n_pts - 1) as f64;
        let mut slopes = vec![0.0; n_pts * dof];
        if n_pts == 2 {
            for j in 0..dof {
                slopes[j] = y(1, j) - y(0, j);
                slopes[dof + j] = slopes[j];
            }
            return Ok(Self {
                dof,
                values,
                slopes,
            });
        }
        let last = n_pts - 1;
        for j in 0..dof {
            slopes[j] = (-3.0 * y(0, j) + 4.0 * y(1, j) - y(2, j)) / (2.0 * h);
            slopes[last * dof + j] =
                (3.0 * y(last, j) - 4.0 * y(last - 1, j) + y(last - 2, j)) / (2.0 * h);
        }
        let m = n_pts - 2;
        let a = Mat::from_fn(m, m, |r, c| match r.abs_diff(c) {
            0 => 4.0,
            1 => 1.0,
            _ => 0.0,
        });
        let mut rhs = Mat::from_fn(m, dof, |r, j| {
            let k = r + 1;
            let mut v = 3.0 * (y(k + 1, j) - y(k - 1, j)) / h;
            if k == 1 {
                v -= slopes[j];
            }
            if k == last - 1 {
                v -= slopes[last * dof + j];
            }
            v
        });
        let llt = a
            .llt(faer::Side::Lower)
            .map_err(|e| Error::InvalidInput(format!("spline system: {e:?}")))?;
        llt.solve_in_place(rhs.as_mut());
        for r in 0..m {
            for j in 0..dof {
                slopes[(r + 1) * dof + j] = rhs[(r, j)];
            }
        }
        Ok(Self {
            dof,
            values,
            slopes,
        })
    }

    /// Number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of waypoints.
    #[must_use]
    pub fn points(&self) -> usize {
        self.values.len() / self.dof.max(1)
    }

    /// The `k`-th waypoint.
    ///
    /// # Panics
    /// If `k >= self.points()`.
    #[must_use]
    pub fn waypoint(&self, k: usize) -> &[f64] {
        &self.values[k * self.dof..(k + 1) * self.dof]
    }

    /// Writes `q(s)`, `dq/ds` and `d2q/ds2` (s clamped to `[0, 1]`).
    ///
    /// # Panics
    /// If a slice is shorter than [`Self::dof`].
    pub fn eval_into(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let segs = self.points() - 1;
        let h = 1.0 / segs as f64;
        let s = s.clamp(0.0, 1.0);
        let k = ((s / h).floor() as usize).min(segs - 1);
        let u = (s - k as f64 * h) / h;
        let (u2, u3) = (u * u, u * u * u);
        // Hermite basis and its derivatives in u (d/ds = d/du / h).
        let b = [
            2.0 * u3 - 3.0 * u2 + 1.0,
            u3 - 2.0 * u2 + u,
            -2.0 * u3 + 3.0 * u2,
            u3 - u2,
        ];
        let db = [
            6.0 * u2 - 6.0 * u,
            3.0 * u2 - 4.0 * u + 1.0,
            -6.0 * u2 + 6.0 * u,
            3.0 * u2 - 2.0 * u,
        ];
        let ddb = [
            12.0 * u - 6.0,
            6.0 * u - 4.0,
            -12.0 * u + 6.0,
            6.0 * u - 2.0,
        ];
        let d = self.dof;
        for j in 0..d {
            let c = [
                self.values[k * d + j],
                h * self.slopes[k * d + j],
                self.values[(k + 1) * d + j],
                h * self.slopes[(k + 1) * d + j],
            ];
            let dot = |w: &[f64; 4]| w.iter().zip(&c).map(|(a, b)| a * b).sum::<f64>();
            q[j] = dot(&b);
            dq[j] = dot(&db) / h;
            ddq[j] = dot(&ddb) / (h * h);
        }
    }

    /// `(q, dq/ds, d2q/ds2)` at `s`.
    #[must_use]
    pub fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.dof;
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.eval_into(s, &mut q, &mut dq, &mut ddq);
        (q, dq, ddq)
    }
}
