//! Numeric inverse kinematics for any chain: Levenberg-Marquardt on the task
//! error, joint limits enforced by clamping every step, random restarts.
//!
//! Each step solves `(J J^T + lambda I) y = e`, `dq = J^T y` in task space (3,
//! 5 or 6 rows, so the system is at most 6x6 whatever the arm), accepts it only
//! if the error falls (then `lambda` shrinks) and otherwise raises `lambda`
//! (Levenberg-Marquardt). The task error is:
//! * pose: `[p* - p, log(R* R^T)]` (metres, radians);
//! * position: `p* - p`;
//! * position + approach axis: `p* - p` and the rotation vector taking the
//!   tool's axis onto the target's, expressed on the two directions
//!   perpendicular to the axis (rotation about the axis is free: what a 5-DOF arm
//!   can do).
//!
//! Allocation-free: fixed stack buffers of [`MAX_JOINTS`] columns.

use nalgebra::{Isometry3, Rotation3, Vector3};

use crate::chain::{Frame, MAX_JOINTS, SerialChain};
use crate::error::{Error, Result};

/// An axis of the tool frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ToolAxis {
    /// x.
    X,
    /// y.
    Y,
    /// z (the usual approach axis).
    #[default]
    Z,
}

impl ToolAxis {
    pub(crate) fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Z => 2,
        }
    }
}

/// What the IK must match.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum IkMode {
    /// Position and orientation (6-D).
    Pose,
    /// Position only (3-D).
    Position,
    /// Position and the direction of one tool axis (5-D): the grasp of a 5-DOF arm.
    PositionAndAxis(ToolAxis),
}

/// IK options; start from `Default` and set fields.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct IkOptions {
    /// Position tolerance, metres (1e-9).
    pub position_tolerance: f64,
    /// Orientation tolerance, radians (1e-9).
    pub orientation_tolerance: f64,
    /// Steps per attempt at most (100); attempts that stall end sooner.
    pub max_iterations: usize,
    /// Random restarts after the attempt from the seed (100).
    pub restarts: usize,
    /// Seed of the restarts' random configurations.
    pub seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            max_iterations: 100,
            restarts: 100,
            seed: 0,
        }
    }
}

impl IkOptions {
    /// With other tolerances.
    #[must_use]
    pub fn with_tolerance(mut self, position: f64, orientation: f64) -> Self {
        self.position_tolerance = position;
        self.orientation_tolerance = orientation;
        self
    }
}

/// A solution: the joints and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values, within limits.
    pub q: Vec<f64>,
    /// Steps taken in the successful attempt.
    pub iterations: usize,
    /// Attempts before the one that succeeded (0: the first: the seed's with
    /// [`SerialChain::ik`], the nearest start with [`crate::IkSolver`]).
    pub restarts: usize,
    /// Final position error, metres.
    pub position_error: f64,
    /// Final orientation error, radians (0 in position mode).
    pub orientation_error: f64,
}

/// The rotation vector (axis times angle) of a rotation matrix, accurate to
/// machine precision at small angles too: `theta = atan2(|v|, (tr R - 1) / 2)`
/// with `v` the axial vector of `(R - R^T) / 2` (`|v| = sin theta`), whereas the
/// usual `acos((tr R - 1) / 2)` loses half the digits near 0. Near pi, where `v`
/// vanishes, nalgebra's eigen-based form is used.
#[must_use]
pub fn log_rotation(r: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = (r.trace() - 1.0) * 0.5;
    if s > 1e-6 || c > 0.0 {
        let theta = s.atan2(c);
        if s > 1e-300 { v * (theta / s) } else { v }
    } else {
        Rotation3::from_matrix_unchecked(*r).scaled_axis()
    }
}

/// The task error of a tool frame: up to 6 rows, and (position, orientation)
/// norms.
#[inline]
fn task_error(
    frame: &Frame,
    target: &Frame,
    mode: IkMode,
) -> ([f64; 6], usize, f64, f64, [Vector3<f64>; 2]) {
    let dp = target.p - frame.p;
    let mut e = [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0];
    let none = [Vector3::zeros(), Vector3::zeros()];
    match mode {
        IkMode::Position => (e, 3, dp.norm(), 0.0, none),
        IkMode::Pose => {
            let w = log_rotation(&(target.r * frame.r.transpose()));
            e[3] = w.x;
            e[4] = w.y;
            e[5] = w.z;
            (e, 6, dp.norm(), w.norm(), none)
        }
        IkMode::PositionAndAxis(axis) => {
            let k = axis.index();
            let a: Vector3<f64> = frame.r.column(k).into();
            let b: Vector3<f64> = target.r.column(k).into();
            let c = a.cross(&b);
            let angle = c.norm().atan2(a.dot(&b));
            // Two unit vectors perpendicular to the current axis.
            let helper = if a.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let u1 = a.cross(&helper).normalize();
            let u2 = a.cross(&u1);
            let w = if c.norm() > 1e-300 {
                c * (angle / c.norm())
            } else if angle > 1.0 {
                u1 * angle
            } else {
                Vector3::zeros()
            };
            e[3] = u1.dot(&w);
            e[4] = u2.dot(&w);
            (e, 5, dp.norm(), angle, [u1, u2])
        }
    }
}

/// Solves `a y = b` for symmetric positive definite `a` (m <= 6) by Cholesky.
#[inline]
#[allow(clippy::needless_range_loop)] // triangular index loops read best as such
fn solve_spd(a: &mut [[f64; 6]; 6], b: &mut [f64; 6], m: usize) -> bool {
    // Reciprocals of the factor's diagonal: one division per row instead of one
    // per entry (divisions dominated this solve).
    let mut inv = [0.0; 6];
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return false;
                }
                a[i][i] = s.sqrt();
                inv[i] = 1.0 / a[i][i];
            } else {
                a[i][j] = s * inv[j];
            }
        }
    }
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s * inv[i];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= a[k][i] * b[k];
        }
        b[i] = s * inv[i];
    }
    true
}

/// An attempt whose squared error has not fallen below `STALL_RATIO` times its
/// value `STALL_WINDOW` steps ago is given up.
const STALL_WINDOW: usize = 3;
const STALL_RATIO: f64 = 0.3;
/// ... unless it is already this close (metres + radians): near a solution the
/// steps can be slow (a large damping, a joint at its limit) but they arrive.
const STALL_FLOOR: f64 = 1e-4;

/// Damping past which an attempt is given up as stuck (a restart is cheaper).
const MAX_DAMPING: f64 = 1e3;

/// Where an attempt starts: a configuration, with its tool frame and Jacobian
/// columns when they are known already (a table entry).
#[derive(Clone, Copy)]
pub(crate) struct Start<'a> {
    pub(crate) q: &'a [f64],
    pub(crate) known: Option<(&'a Frame, &'a [[f64; 6]])>,
}

impl<'a> Start<'a> {
    pub(crate) fn at(q: &'a [f64]) -> Self {
        Self { q, known: None }
    }
}

pub(crate) struct Attempt {
    q: [f64; MAX_JOINTS],
    iterations: usize,
    pos: f64,
    ori: f64,
    converged: bool,
}

impl SerialChain {
    /// A configuration drawn uniformly within the joint limits (joints without
    /// limits within ±2π), written to `q`, one draw per joint in order.
    pub(crate) fn random_configuration(&self, rng: &mut crate::rng::SplitMix64, q: &mut [f64]) {
        for (s, j) in q.iter_mut().zip(self.joints()) {
            let (lo, hi) = (
                j.limits.0.max(-std::f64::consts::TAU),
                j.limits.1.min(std::f64::consts::TAU),
            );
            *s = lo + (hi - lo) * rng.next_f64();
        }
    }

    /// Clamps `q` into the joint limits (infinite limits pass through).
    fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(self.joints()) {
            *v = v.clamp(j.limits.0, j.limits.1);
        }
    }

    pub(crate) fn attempt(
        &self,
        target: &Frame,
        mode: IkMode,
        start: Start<'_>,
        opt: &IkOptions,
    ) -> Attempt {
        let n = self.dof();
        let mut q = [0.0; MAX_JOINTS];
        q[..n].copy_from_slice(start.q);
        self.clamp(&mut q[..n]);
        // The current Jacobian and a trial's: two buffers, swapped on acceptance.
        let mut jacs = [[[0.0; 6]; MAX_JOINTS]; 2];
        let mut cur = 0;
        let frame = match start.known {
            Some((frame, jac)) if q[..n] == *start.q => {
                jacs[cur][..n].copy_from_slice(jac);
                *frame
            }
            _ => self.jacobian_frame(&q[..n], &mut jacs[cur]),
        };
        // Task-space rows of the Jacobian, columns 0..n used.
        let mut rows = [[0.0; MAX_JOINTS]; 6];
        let (mut e, mut m, mut pos, mut ori, mut basis) = task_error(&frame, target, mode);
        let mut cost: f64 = e[..m].iter().map(|v| v * v).sum();
        let mut lambda = 1e-3;
        let done =
            |pos: f64, ori: f64| pos <= opt.position_tolerance && ori <= opt.orientation_tolerance;
        let mut history = [f64::INFINITY; STALL_WINDOW];
        for it in 0..opt.max_iterations {
            // Give up early on an attempt that has stopped converging: a
            // converging LM attempt shrinks its error many times over within a
            // few steps; a restart is cheaper than waiting.
            let old = history[it % STALL_WINDOW];
            history[it % STALL_WINDOW] = cost;
            if it >= STALL_WINDOW && cost > STALL_RATIO * old && pos + ori > STALL_FLOOR {
                return Attempt {
                    q,
                    iterations: it,
                    pos,
                    ori,
                    converged: false,
                };
            }
            if done(pos, ori) {
                return Attempt {
                    q,
                    iterations: it,
                    pos,
                    ori,
                    converged: true,
                };
            }
            // Task-space rows of the Jacobian for this mode.
            for c in 0..n {
                let col = &jacs[cur][c];
                rows[0][c] = col[0];
                rows[1][c] = col[1];
                rows[2][c] = col[2];
                match mode {
                    IkMode::Position => {}
                    IkMode::Pose => {
                        rows[3][c] = col[3];
                        rows[4][c] = col[4];
                        rows[5][c] = col[5];
                    }
                    IkMode::PositionAndAxis(_) => {
                        let w = Vector3::new(col[3], col[4], col[5]);
                        rows[3][c] = basis[0].dot(&w);
                        rows[4][c] = basis[1].dot(&w);
                    }
                }
            }
            let gram = |rows: &[[f64; MAX_JOINTS]; 6]| {
                let mut jjt = [[0.0; 6]; 6];
                for a in 0..m {
                    for b in 0..=a {
                        let s: f64 = (0..n).map(|c| rows[a][c] * rows[b][c]).sum();
                        jjt[a][b] = s;
                        jjt[b][a] = s;
                    }
                }
                jjt
            };
            let mut jjt = gram(&rows);
            let mut accepted = false;
            let mut blocked = false;
            while lambda < MAX_DAMPING {
                let mut a = jjt;
                for (i, row) in a.iter_mut().enumerate().take(m) {
                    row[i] += lambda;
                }
                let mut y = e;
                if !solve_spd(&mut a, &mut y, m) {
                    lambda *= 10.0;
                    continue;
                }
                let mut trial = q;
                for c in 0..n {
                    trial[c] += (0..m).map(|r| rows[r][c] * y[r]).sum::<f64>();
                }
                // A joint at its limit that the step pushes further out takes no
                // part: drop its column and solve again (an active set), instead
                // of letting the clamp spoil the step of the others.
                if !blocked {
                    let mut any = false;
                    for (c, j) in self.joints().iter().enumerate() {
                        let (lo, hi) = j.limits;
                        if (q[c] <= lo && trial[c] < lo) || (q[c] >= hi && trial[c] > hi) {
                            for row in rows.iter_mut().take(m) {
                                row[c] = 0.0;
                            }
                            any = true;
                        }
                    }
                    if any {
                        blocked = true;
                        jjt = gram(&rows);
                        continue;
                    }
                }
                self.clamp(&mut trial[..n]);
                // The trial's Jacobian comes with its FK at little extra cost, and
                // is the next step's if the trial is accepted.
                let f = self.jacobian_frame(&trial[..n], &mut jacs[1 - cur]);
                let t2 = task_error(&f, target, mode);
                let c2: f64 = t2.0[..t2.1].iter().map(|v| v * v).sum();
                if c2 < cost {
                    q = trial;
                    lambda = (lambda * 0.3).max(1e-12);
                    accepted = true;
                    cur = 1 - cur;
                    (e, m, pos, ori, basis) = t2;
                    cost = c2;
                    break;
                }
                lambda *= 10.0;
            }
            if !accepted {
                // No step lowers the error: a local minimum (or a limit).
                return Attempt {
                    q,
                    iterations: it,
                    pos,
                    ori,
                    converged: done(pos, ori),
                };
            }
        }
        Attempt {
            q,
            iterations: opt.max_iterations,
            pos,
            ori,
            converged: done(pos, ori),
        }
    }

    /// Inverse kinematics from a seed: tries the seed, then random configurations
    /// within the limits, and returns the first that meets the tolerances.
    ///
    /// ```
    /// use kinematics::{IkMode, IkOptions, SerialChain};
    /// let arm = SerialChain::eod5();
    /// let q0 = [0.3, -0.8, 1.2, -0.4, 0.1];
    /// let target = arm.fk(&q0)?;
    /// let sol = arm.ik(&target, &[0.0; 5], IkMode::Pose, &IkOptions::default())?;
    /// let reached = arm.fk(&sol.q)?;
    /// assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9);
    /// # Ok::<(), kinematics::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::JointCount`] / [`Error::NotFinite`] for a bad seed or target;
    /// [`Error::Unreachable`] with the closest configuration found when no attempt
    /// meets the tolerances.
    pub fn ik(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        mode: IkMode,
        options: &IkOptions,
    ) -> Result<IkSolution> {
        self.check(seed)?;
        let t = checked_target(target)?;
        self.search(&t, mode, options, std::iter::once(Start::at(seed)))
    }

    /// Attempts from each of `starts` in turn, then from `options.restarts`
    /// random configurations; the first attempt that meets the tolerances wins.
    pub(crate) fn search<'a>(
        &self,
        t: &Frame,
        mode: IkMode,
        options: &IkOptions,
        starts: impl Iterator<Item = Start<'a>>,
    ) -> Result<IkSolution> {
        let n = self.dof();
        let mut rng = crate::rng::SplitMix64::new(options.seed);
        let mut best: Option<Attempt> = None;
        let mut start = [0.0; MAX_JOINTS];
        let mut given = starts.peekable();
        let first = given.peek().is_some();
        let mut tried = 0;
        let mut attempt = |start: Start<'_>, tried: usize| -> Option<IkSolution> {
            let a = self.attempt(t, mode, start, options);
            if a.converged {
                return Some(IkSolution {
                    q: a.q[..n].to_vec(),
                    iterations: a.iterations,
                    restarts: tried,
                    position_error: a.pos,
                    orientation_error: a.ori,
                });
            }
            if best.as_ref().is_none_or(|b| a.pos + a.ori < b.pos + b.ori) {
                best = Some(a);
            }
            None
        };
        for s in given {
            if let Some(sol) = attempt(s, tried) {
                return Ok(sol);
            }
            tried += 1;
        }
        let randoms = if first {
            options.restarts
        } else {
            options.restarts + 1
        };
        for _ in 0..randoms {
            self.random_configuration(&mut rng, &mut start[..n]);
            if let Some(sol) = attempt(Start::at(&start[..n]), tried) {
                return Ok(sol);
            }
            tried += 1;
        }
        let b = best.expect("at least one attempt");
        Err(Error::Unreachable {
            best: b.q[..n].to_vec(),
            position_error: b.pos,
            orientation_error: b.ori,
            restarts: tried.saturating_sub(1),
        })
    }
}

/// The target as a frame, checked to be finite.
pub(crate) fn checked_target(target: &Isometry3<f64>) -> Result<Frame> {
    let t = Frame::from_isometry(target);
    if t.p.iter().chain(t.r.iter()).any(|v| !v.is_finite()) {
        return Err(Error::NotFinite {
            what: "the target pose",
        });
    }
    Ok(t)
}
