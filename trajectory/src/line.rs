//! Cartesian straight-line segments: the tool point moves along a line with its
//! approach axis held, each of N points solved by IK seeded with the previous
//! solution, the joint waypoints joined by a C2 spline ([`JointSpline`]), and
//! the spline timed by a rest-to-rest quintic `s(t)` so that the tool's speed
//! along the line starts and ends at zero with no velocity or acceleration step.
//!
//! Joints: `q(t) = Q(s(t))`, so `q' = Q_s s'` and `q'' = Q_ss s'^2 + Q_s s''`
//! (chain rule). The shortest period meeting joint limits `v`, `a` and tool
//! limits follows from `s(t) = sigma(t / T)`: `q' = Q_s sigma' / T` and
//! `q'' = (Q_ss sigma'^2 + Q_s sigma'') / T^2`, so `T_v = max |Q_s sigma'| / v`
//! and `T_a = sqrt(max |Q_ss sigma'^2 + Q_s sigma''| / a)`, the maxima taken over a
//! dense grid of `tau` (and 1 % added for what lies between grid points).
//!
//! Branch switches: consecutive IK solutions are accepted only if refining the
//! Cartesian interval shows the joints moving continuously (each half of the
//! interval must carry at most 3/4 of the joint change, recursively, until the
//! change is below [`CONTINUITY_STEP`]); a jump that does not shrink is a
//! [`Error::BranchSwitch`].

use kinematics::{IkMode, IkOptions, SerialChain, ToolAxis};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::collision::segment_distance;
use crate::error::{Error, Result, is_positive};
use crate::limits::Limits;
use crate::poly::Profile;
use crate::spline::JointSpline;

/// A joint change (radians, largest joint) below which two IK solutions count
/// as continuous without further refinement.
pub const CONTINUITY_STEP: f64 = 1e-3;

/// Most IK points on one line (1000: 0.1 mm apart on a 10 cm descent). The
/// spline's system is solved densely by faer (N^2 memory, N^3 / 3 flops:
/// 8 MB and a few tens of ms at the limit).
pub const MAX_LINE_POINTS: usize = 1000;

/// Bisection levels tried before a joint jump is called a branch switch.
const CONTINUITY_DEPTH: usize = 12;

/// How the tool is held along a line: its approach axis (tool z) and,
/// optionally, its roll about that axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolOrientation {
    /// Direction of the tool z axis, base frame (any length > 0); `(0, 0, -1)`
    /// points the gripper down.
    pub approach: Vector3<f64>,
    /// Angle about the base z axis of the tool x axis (the direction the jaws
    /// close along), radians; `None` leaves the roll free. A parallel gripper is
    /// symmetric, so `yaw` and `yaw + pi` are treated as the same grasp.
    pub yaw: Option<f64>,
}

impl Default for ToolOrientation {
    fn default() -> Self {
        Self {
            approach: -Vector3::z(),
            yaw: None,
        }
    }
}

impl ToolOrientation {
    fn check(&self) -> Result<Vector3<f64>> {
        let n = self.approach.norm();
        if !(n.is_finite() && n > 1e-12) || self.yaw.is_some_and(|y| !y.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "tool orientation: approach {:?} and yaw {:?} must be finite, approach non-zero",
                self.approach, self.yaw
            )));
        }
        Ok(self.approach / n)
    }

    /// The tool x axis the yaw asks for: perpendicular to the approach, nearest
    /// to `(cos yaw, sin yaw, 0)`.
    fn jaw_axis(&self, approach: &Vector3<f64>) -> Option<Vector3<f64>> {
        let (s, c) = self.yaw?.sin_cos();
        let want = Vector3::new(c, s, 0.0);
        let x = want - approach * approach.dot(&want);
        (x.norm() > 1e-9).then(|| x.normalize())
    }
}

/// Solves IK for one tool position with the given orientation, nearest `seed`.
/// `restarts` random restarts are allowed for the numeric solver (the closed
/// form for eod5 needs none).
pub(crate) fn solve_point(
    chain: &SerialChain,
    position: &Vector3<f64>,
    orientation: &ToolOrientation,
    seed: &[f64],
    restarts: usize,
) -> std::result::Result<Vec<f64>, String> {
    let approach = orientation.check().map_err(|e| e.to_string())?;
    let jaw = orientation.jaw_axis(&approach);
    if chain.is_eod5() {
        let lim: Vec<(f64, f64)> = chain.joints().iter().map(|j| j.limits).collect();
        let lim: [(f64, f64); 5] = lim.try_into().map_err(|_| "eod5 has 5 joints")?;
        let s: [f64; 5] = seed.try_into().map_err(|_| "eod5 needs 5 seed values")?;
        let mut q = kinematics::eod5_ik_nearest(position, &approach, &s, &lim)
            .ok_or("no closed-form solution within the joint limits")?;
        if let Some(x) = jaw {
            q[4] = wrist_for_jaw(chain, &q, &approach, &x, s[4], lim[4])?;
        }
        return Ok(q.to_vec());
    }
    // Numeric: a full pose when the roll matters, else position + approach.
    let z = approach;
    let x = jaw.unwrap_or_else(|| {
        let helper = if z.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        (helper - z * z.dot(&helper)).normalize()
    });
    let rot = Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]);
    let target = Isometry3::from_parts(
        Translation3::from(*position),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    let mode = if jaw.is_some() {
        IkMode::Pose
    } else {
        IkMode::PositionAndAxis(ToolAxis::Z)
    };
    let mut options = IkOptions::default();
    // From the seed alone first: a solution found there is the seed's own branch.
    options.restarts = 0;
    match chain.ik(&target, seed, mode, &options) {
        Ok(sol) => return Ok(sol.q),
        Err(e) if restarts == 0 => return Err(e.to_string()),
        Err(_) => {}
    }
    // Random restarts find a solution, not the nearest one: collect a few from
    // independent restart sequences and keep the one nearest the seed (largest
    // joint change), so the approach does not swing the arm round needlessly.
    options.restarts = restarts;
    let mut best: Option<Vec<f64>> = None;
    let mut last_err = String::new();
    for k in 0..NEAREST_TRIES {
        options.seed = k;
        match chain.ik(&target, seed, mode, &options) {
            Ok(sol) => {
                if best
                    .as_ref()
                    .is_none_or(|b| max_step(&sol.q, seed) < max_step(b, seed))
                {
                    best = Some(sol.q);
                }
            }
            Err(e) => last_err = e.to_string(),
        }
    }
    best.ok_or(last_err)
}

/// Independent restart sequences tried by [`solve_point`] when the seed's own
/// attempt fails.
const NEAREST_TRIES: u64 = 6;

/// The wrist roll (last joint, assumed to turn about the approach axis) that
/// points the tool x axis along `jaw`, or along `-jaw` (the same grasp), whichever
/// within limits is nearest `seed`.
fn wrist_for_jaw(
    chain: &SerialChain,
    q: &[f64; 5],
    approach: &Vector3<f64>,
    jaw: &Vector3<f64>,
    seed: f64,
    (lo, hi): (f64, f64),
) -> std::result::Result<f64, String> {
    let mut q0 = *q;
    q0[4] = 0.0;
    let pose = chain.fk(&q0).map_err(|e| e.to_string())?;
    let x0 = pose.rotation * Vector3::x();
    // Signed angle from x0 to jaw about the approach.
    let base = approach.dot(&x0.cross(jaw)).atan2(x0.dot(jaw));
    let pi = std::f64::consts::PI;
    (-3..=3)
        .map(|k| base + f64::from(k) * pi)
        .filter(|w| (lo..=hi).contains(w))
        .min_by(|a, b| (a - seed).abs().total_cmp(&(b - seed).abs()))
        .ok_or_else(|| "no wrist roll within its limits gives the asked yaw".to_owned())
}

/// A timed straight-line segment of the tool: IK waypoints, their spline and
/// the quintic time law.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSegment {
    spline: JointSpline,
    from: Vector3<f64>,
    to: Vector3<f64>,
    period: f64,
    reversed: bool,
}

/// What a Cartesian line needs besides the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRequest {
    /// Where the tool point starts (base frame, metres).
    pub from: Vector3<f64>,
    /// Where it ends.
    pub to: Vector3<f64>,
    /// The orientation held along the line.
    pub orientation: ToolOrientation,
    /// IK points on the line, ends included (>= 2).
    pub points: usize,
    /// Largest tolerated distance of the tool from the line between the IK
    /// points, metres.
    pub tolerance: f64,
    /// The period, seconds; `None`: the shortest the limits allow.
    pub period: Option<f64>,
    /// Largest tool speed along the line, m/s (used when `period` is `None`).
    pub tool_speed: f64,
    /// Largest tool acceleration along the line, m/s^2.
    pub tool_acceleration: f64,
}

impl LineSegment {
    /// Plans the line: IK at `points` equally spaced points from `from` to `to`,
    /// the first seeded with `seed`, then the spline and its timing.
    ///
    /// ```
    /// use kinematics::SerialChain;
    /// use nalgebra::Vector3;
    /// use trajectory::{LineRequest, LineSegment, Limits, ToolOrientation};
    /// let arm = SerialChain::eod5();
    /// let req = LineRequest {
    ///     from: Vector3::new(1.02, 0.27, 0.22),
    ///     to: Vector3::new(1.02, 0.27, 0.12),
    ///     orientation: ToolOrientation::default(),
    ///     points: 20,
    ///     tolerance: 1e-4,
    ///     period: None,
    ///     tool_speed: 0.1,
    ///     tool_acceleration: 0.25,
    /// };
    /// let seed = [0.26, -0.85, 1.32, -0.47, 0.0];
    /// let line = LineSegment::plan(&arm, &req, &seed, &Limits::for_chain(&arm, 0.5, 1.0), "descend")?;
    /// let end = line.state_at(line.period());
    /// let p = arm.fk(&end.q)?.translation.vector;
    /// assert!((p - req.to).norm() < 1e-9);
    /// assert!(end.qd.iter().all(|v| v.abs() < 1e-12));
    /// # Ok::<(), trajectory::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for non-finite points, fewer than 2 points, a bad
    /// tolerance, speed or period; [`Error::Unreachable`] naming the first point
    /// with no IK solution; [`Error::BranchSwitch`]; [`Error::OffLine`] when the
    /// spline strays more than `tolerance` from the line (use more points).
    pub fn plan(
        chain: &SerialChain,
        req: &LineRequest,
        seed: &[f64],
        limits: &Limits,
        segment: &'static str,
    ) -> Result<Self> {
        check_request(req)?;
        limits.check_len(chain.dof())?;
        chain.check(seed)?;
        let n = req.points;
        let point = |s: f64| req.from + (req.to - req.from) * s;
        let unreachable = |index: usize, s: f64, reason: String| Error::Unreachable {
            segment,
            index,
            position: point(s),
            reason,
        };
        let mut waypoints: Vec<Vec<f64>> = Vec::with_capacity(n);
        let mut prev = seed.to_vec();
        for k in 0..n {
            let s = k as f64 / (n - 1) as f64;
            // The first point may need restarts; later ones continue from the last.
            let restarts = if k == 0 {
                IkOptions::default().restarts
            } else {
                0
            };
            let q = solve_point(chain, &point(s), &req.orientation, &prev, restarts)
                .map_err(|r| unreachable(k, s, r))?;
            if k > 0 {
                let s0 = (k - 1) as f64 / (n - 1) as f64;
                check_continuous(chain, req, &prev, &q, (s0, s), 0).map_err(|jump| {
                    Error::BranchSwitch {
                        segment,
                        index: k - 1,
                        jump,
                    }
                })?;
            }
            prev.clone_from(&q);
            waypoints.push(q);
        }
        let spline = JointSpline::through(&waypoints)?;
        let mut line = Self {
            spline,
            from: req.from,
            to: req.to,
            period: 1.0,
            reversed: false,
        };
        let deviation = line.max_deviation(chain, 8)?;
        if deviation > req.tolerance {
            return Err(Error::OffLine {
                segment,
                deviation,
                tolerance: req.tolerance,
            });
        }
        line.period = match req.period {
            Some(t) => t,
            None => line.shortest_period(limits, req.tool_speed, req.tool_acceleration),
        };
        Ok(line)
    }

    /// The same path travelled backwards (`to` to `from`), same period.
    #[must_use]
    pub fn reversed(&self) -> Self {
        Self {
            reversed: !self.reversed,
            ..self.clone()
        }
    }

    /// Period, seconds.
    #[must_use]
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Start and end of the tool point, in the direction of travel.
    #[must_use]
    pub fn ends(&self) -> (Vector3<f64>, Vector3<f64>) {
        if self.reversed {
            (self.to, self.from)
        } else {
            (self.from, self.to)
        }
    }

    /// The joint spline (in the direction `from` to `to`).
    #[must_use]
    pub fn spline(&self) -> &JointSpline {
        &self.spline
    }

    /// Writes the state at `t` (clamped to `[0, period]`).
    ///
    /// # Panics
    /// If a slice is shorter than the chain's dof.
    pub fn eval_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let tau = if self.period > 0.0 {
            (t / self.period).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (mut s, ds, dds) = Profile::Quintic.shape(tau);
        let (ds, dds) = if self.period > 0.0 {
            (ds / self.period, dds / (self.period * self.period))
        } else {
            (0.0, 0.0)
        };
        let (mut ds, mut dds) = (ds, dds);
        if self.reversed {
            s = 1.0 - s;
            ds = -ds;
            dds = -dds;
        }
        // q' and q'' by the chain rule (module docs); qd and qdd hold Q_s, Q_ss first.
        self.spline.eval_into(s, q, qd, qdd);
        for j in 0..self.spline.dof() {
            let (qs, qss) = (qd[j], qdd[j]);
            qd[j] = qs * ds;
            qdd[j] = qss * ds * ds + qs * dds;
        }
    }

    /// The state at `t`.
    #[must_use]
    pub fn state_at(&self, t: f64) -> crate::State {
        let n = self.spline.dof();
        let mut st = crate::State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.eval_into(t, &mut st.q, &mut st.qd, &mut st.qdd);
        st
    }

    /// The largest distance of the tool point from the line, checked at the
    /// waypoints and `per_interval` points between each pair.
    ///
    /// # Errors
    /// From forward kinematics.
    pub fn max_deviation(&self, chain: &SerialChain, per_interval: usize) -> Result<f64> {
        let m = (self.spline.points() - 1) * (per_interval + 1);
        let n = self.spline.dof();
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut worst = 0.0f64;
        for i in 0..=m {
            self.spline
                .eval_into(i as f64 / m as f64, &mut q, &mut dq, &mut ddq);
            let p = chain.fk(&q)?.translation.vector;
            worst = worst.max(segment_distance(&p, &self.from, &self.to));
        }
        Ok(worst)
    }

    /// The shortest period for which the joints stay within `limits` and the
    /// tool within `tool_speed` / `tool_acceleration` (module docs).
    fn shortest_period(&self, limits: &Limits, tool_speed: f64, tool_acceleration: f64) -> f64 {
        const GRID: usize = 1024;
        let n = self.spline.dof();
        let (mut q, mut qs, mut qss) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut tv, mut ta2) = (0.0f64, 0.0f64);
        for i in 0..=GRID {
            let (s, ds, dds) = Profile::Quintic.shape(i as f64 / GRID as f64);
            self.spline.eval_into(s, &mut q, &mut qs, &mut qss);
            for j in 0..n {
                tv = tv.max((qs[j] * ds).abs() / limits.velocity[j]);
                ta2 = ta2.max((qss[j] * ds * ds + qs[j] * dds).abs() / limits.acceleration[j]);
            }
        }
        let len = (self.to - self.from).norm();
        let tool = (Profile::Quintic.peak_velocity_factor() * len / tool_speed)
            .max((Profile::Quintic.peak_acceleration_factor() * len / tool_acceleration).sqrt());
        (1.01 * tv.max(ta2.sqrt())).max(tool)
    }
}

fn check_request(req: &LineRequest) -> Result<()> {
    let bad = |m: String| Err(Error::InvalidInput(m));
    if !req.from.iter().chain(req.to.iter()).all(|v| v.is_finite()) {
        return bad("line end points must be finite".into());
    }
    if req.points < 2 || req.points > MAX_LINE_POINTS {
        return bad(format!(
            "a line needs at least 2 points and at most {MAX_LINE_POINTS}, got {}",
            req.points
        ));
    }
    if !is_positive(req.tolerance) {
        return bad(format!("line tolerance must be > 0, got {}", req.tolerance));
    }
    if !is_positive(req.tool_speed) || !is_positive(req.tool_acceleration) {
        return bad("tool speed and acceleration limits must be > 0".into());
    }
    if let Some(t) = req.period
        && !(t.is_finite() && t > 0.0)
    {
        return bad(format!("line period must be positive and finite, got {t}"));
    }
    req.orientation.check().map(|_| ())
}

/// Largest absolute difference of two joint vectors.
pub(crate) fn max_step(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `Ok` if the IK solutions `qa` at `s.0` and `qb` at `s.1` are joined by a
/// continuous joint motion (module docs), else `Err(jump)`.
fn check_continuous(
    chain: &SerialChain,
    req: &LineRequest,
    qa: &[f64],
    qb: &[f64],
    (sa, sb): (f64, f64),
    depth: usize,
) -> std::result::Result<(), f64> {
    let d = max_step(qa, qb);
    if d <= CONTINUITY_STEP {
        return Ok(());
    }
    if depth >= CONTINUITY_DEPTH {
        return Err(d);
    }
    let sm = 0.5 * (sa + sb);
    let p = req.from + (req.to - req.from) * sm;
    let Ok(qm) = solve_point(chain, &p, &req.orientation, qa, 0) else {
        return Err(d);
    };
    let (d1, d2) = (max_step(qa, &qm), max_step(&qm, qb));
    if d1 > 0.75 * d {
        check_continuous(chain, req, qa, &qm, (sa, sm), depth + 1)?;
    }
    if d2 > 0.75 * d {
        check_continuous(chain, req, &qm, qb, (sm, sb), depth + 1)?;
    }
    Ok(())
}
