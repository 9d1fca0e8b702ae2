//! Joint-space polynomial segments: the paper's cubic (Eq. 14-15), the quintic,
//! and the synchronised rest-to-rest segment whose period is the shortest the
//! joint limits allow.
//!
//! Every joint gets its own polynomial in `t` over one common period `T`, so all
//! joints start and stop together (the paper's requirement). Rest-to-rest, each
//! joint follows `q0 + dq s(t / T)` with one normalised shape `s`:
//! * cubic, `s = 3 tau^2 - 2 tau^3` (Eq. 15's coefficients `a3 = q0`, `a2 = 0`,
//!   `a1 = 3 dq / T^2`, `a0 = -2 dq / T^3`): peak velocity `1.5 dq / T` at mid
//!   period, peak acceleration `6 dq / T^2` at both ends, where it jumps from 0;
//! * quintic, `s = 10 tau^3 - 15 tau^4 + 6 tau^5`: zero velocity *and*
//!   acceleration at both ends, peak velocity `1.875 dq / T`, peak acceleration
//!   `(10 / sqrt 3) dq / T^2`.
//!
//! Because peak velocity scales as `dq / T` and peak acceleration as
//! `dq / T^2`, the shortest period meeting limits `v_j`, `a_j` on every joint is
//! `T = max_j max(k_v |dq_j| / v_j, sqrt(k_a |dq_j| / a_j))`, exactly.

use crate::error::{Error, Result, check_finite};
use crate::limits::Limits;

/// The shape of a rest-to-rest joint-space segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Profile {
    /// The paper's cubic (Eq. 14-15): zero end velocities; the acceleration jumps
    /// at both ends.
    #[default]
    Cubic,
    /// Quintic: zero end velocities and accelerations (bounded jerk).
    Quintic,
}

impl Profile {
    /// Peak of `s'(tau)` over `[0, 1]`: peak velocity is this times `dq / T`.
    #[must_use]
    pub fn peak_velocity_factor(self) -> f64 {
        match self {
            Self::Cubic => 1.5,
            Self::Quintic => 1.875,
        }
    }

    /// Peak of `|s''(tau)|` over `[0, 1]`: peak acceleration is this times `dq / T^2`.
    #[must_use]
    pub fn peak_acceleration_factor(self) -> f64 {
        match self {
            Self::Cubic => 6.0,
            Self::Quintic => 10.0 / 3f64.sqrt(),
        }
    }

    /// `(s, s', s'')` at `tau` in `[0, 1]` (clamped outside).
    #[must_use]
    pub fn shape(self, tau: f64) -> (f64, f64, f64) {
        let t = tau.clamp(0.0, 1.0);
        let t2 = t * t;
        match self {
            Self::Cubic => (t2 * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t), 6.0 - 12.0 * t),
            Self::Quintic => (
                t2 * t * (10.0 + t * (-15.0 + 6.0 * t)),
                30.0 * t2 * (1.0 - t) * (1.0 - t),
                60.0 * t * (1.0 + t * (-3.0 + 2.0 * t)),
            ),
        }
    }

    /// The shortest period that keeps a move of `dq` within `velocity` and
    /// `acceleration` (both positive).
    #[must_use]
    pub fn shortest_period(self, dq: f64, velocity: f64, acceleration: f64) -> f64 {
        let d = dq.abs();
        (self.peak_velocity_factor() * d / velocity)
            .max((self.peak_acceleration_factor() * d / acceleration).sqrt())
    }
}

/// A polynomial of degree at most 5 in `t`, coefficients lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Poly(pub [f64; 6]);

impl Poly {
    /// Value at `t` (Horner).
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, &c| acc * t + c)
    }

    /// The derivative.
    #[must_use]
    pub fn derivative(&self) -> Self {
        let c = &self.0;
        Self([c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4], 5.0 * c[5], 0.0])
    }

    fn degree(&self) -> usize {
        self.0.iter().rposition(|&c| c != 0.0).unwrap_or(0)
    }

    /// The largest `|p(t)|` over `[0, t_end]`: at an end or at a real root of
    /// `p'` inside, found by [`Self::roots_in`].
    #[must_use]
    pub fn max_abs(&self, t_end: f64) -> f64 {
        let mut best = self.eval(0.0).abs().max(self.eval(t_end).abs());
        for r in self.derivative().roots_in(0.0, t_end) {
            best = best.max(self.eval(r).abs());
        }
        best
    }

    /// The real roots in `(a, b)`, ascending. The roots of `p'` cut `[a, b]`
    /// into pieces on which `p` is monotone; each piece whose ends differ in sign
    /// holds exactly one root, found by bisection to the last bit.
    #[must_use]
    pub fn roots_in(&self, a: f64, b: f64) -> Vec<f64> {
        let deg = self.degree();
        // Non-finite input has no meaningful roots (and would never bisect down).
        let finite = a.is_finite() && b.is_finite() && self.0.iter().all(|c| c.is_finite());
        if deg == 0 || !finite || b <= a {
            return Vec::new();
        }
        if deg == 1 {
            let r = -self.0[0] / self.0[1];
            return if r > a && r < b { vec![r] } else { Vec::new() };
        }
        let mut cuts = vec![a];
        cuts.extend(self.derivative().roots_in(a, b));
        cuts.push(b);
        let mut roots = Vec::new();
        for w in cuts.windows(2) {
            let (mut lo, mut hi) = (w[0], w[1]);
            let (flo, fhi) = (self.eval(lo), self.eval(hi));
            if flo == 0.0 {
                if lo > a && roots.last() != Some(&lo) {
                    roots.push(lo);
                }
                continue;
            }
            if flo.signum() == fhi.signum() || fhi == 0.0 {
                continue; // no sign change (a root at `hi` is the next piece's `lo`)
            }
            let rising = fhi > flo;
            // 1100 halvings take any f64 interval down to adjacent floats.
            for _ in 0..1100 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (self.eval(mid) < 0.0) == rising {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        roots
    }
}

/// Joint positions, velocities and accelerations at one instant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct State {
    /// Positions, radians (metres for prismatic joints).
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
}

impl State {
    /// At rest at `q`.
    #[must_use]
    pub fn at_rest(q: &[f64]) -> Self {
        Self {
            q: q.to_vec(),
            qd: vec![0.0; q.len()],
            qdd: vec![0.0; q.len()],
        }
    }
}

/// Checks a segment's boundary vectors (all as long as `q0`, finite) and period
/// (positive, finite).
fn check_boundary(q0: &[f64], others: &[(&str, &[f64])], period: f64) -> Result<()> {
    check_finite("q0", q0)?;
    for (what, v) in others {
        if v.len() != q0.len() {
            return Err(Error::InvalidInput(format!(
                "{what} has {} values, q0 has {}",
                v.len(),
                q0.len()
            )));
        }
        check_finite(what, v)?;
    }
    if period.is_finite() && period > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidInput(format!(
            "the period must be positive and finite, got {period}"
        )))
    }
}

/// One polynomial per joint over a common period.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSegment {
    polys: Vec<Poly>,
    period: f64,
}

impl JointSegment {
    /// The cubic through `q0` at `t = 0` and `q1` at `t = period` with velocities
    /// `v0`, `v1` there (Hermite). With zero velocities this is the paper's Eq. 14-15.
    ///
    /// ```
    /// use trajectory::JointSegment;
    /// let s = JointSegment::cubic(&[0.0, 1.0], &[1.0, -1.0], &[0.0; 2], &[0.0; 2], 2.0)?;
    /// let mid = s.state_at(1.0);
    /// assert!((mid.q[0] - 0.5).abs() < 1e-12 && (mid.qd[0] - 0.75).abs() < 1e-12);
    /// # Ok::<(), trajectory::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for vectors of different lengths, non-finite values
    /// or a period that is not positive and finite.
    pub fn cubic(q0: &[f64], q1: &[f64], v0: &[f64], v1: &[f64], period: f64) -> Result<Self> {
        check_boundary(q0, &[("q1", q1), ("v0", v0), ("v1", v1)], period)?;
        let t = period;
        let polys = (0..q0.len())
            .map(|j| {
                let h = q1[j] - q0[j];
                Poly([
                    q0[j],
                    v0[j],
                    (3.0 * h - (2.0 * v0[j] + v1[j]) * t) / (t * t),
                    (-2.0 * h + (v0[j] + v1[j]) * t) / (t * t * t),
                    0.0,
                    0.0,
                ])
            })
            .collect();
        Ok(Self { polys, period })
    }

    /// The quintic through `q0` and `q1` with velocities `v0`, `v1` and
    /// accelerations `a0`, `a1` at `t = 0` and `t = period`.
    ///
    /// # Errors
    /// As [`Self::cubic`].
    pub fn quintic(
        q0: &[f64],
        q1: &[f64],
        v0: &[f64],
        v1: &[f64],
        a0: &[f64],
        a1: &[f64],
        period: f64,
    ) -> Result<Self> {
        let others = [("q1", q1), ("v0", v0), ("v1", v1), ("a0", a0), ("a1", a1)];
        check_boundary(q0, &others, period)?;
        let t = period;
        let polys = (0..q0.len())
            .map(|j| {
                let (h, v0, v1, a0, a1) = (q1[j] - q0[j], v0[j], v1[j], a0[j], a1[j]);
                Poly([
                    q0[j],
                    v0,
                    0.5 * a0,
                    (20.0 * h - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t * t)
                        / (2.0 * t.powi(3)),
                    (-30.0 * h + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t * t)
                        / (2.0 * t.powi(4)),
                    (12.0 * h - 6.0 * (v1 + v0) * t + (a1 - a0) * t * t) / (2.0 * t.powi(5)),
                ])
            })
            .collect();
        Ok(Self { polys, period })
    }

    /// A rest-to-rest segment of the given shape and period.
    ///
    /// # Errors
    /// As [`Self::cubic`].
    pub fn rest_to_rest(q0: &[f64], q1: &[f64], profile: Profile, period: f64) -> Result<Self> {
        let z = vec![0.0; q0.len()];
        match profile {
            Profile::Cubic => Self::cubic(q0, q1, &z, &z, period),
            Profile::Quintic => Self::quintic(q0, q1, &z, &z, &z, &z, period),
        }
    }

    /// The synchronised rest-to-rest segment: the shortest common period for
    /// which every joint stays within its velocity and acceleration limits
    /// (module docs). Positions are not checked here ([`Limits::check_position`]).
    /// Returns a segment of period 0 (a hold) when `q0 == q1`.
    ///
    /// ```
    /// use trajectory::{JointSegment, Limits, Profile};
    /// let lim = Limits::uniform(2, 0.5, 1.0);
    /// let s = JointSegment::synchronised(&[0.0, 0.0], &[1.0, 0.2], Profile::Cubic, &lim)?;
    /// // Joint 0 is the slowest: velocity bound 1.5 * 1 / 0.5 = 3 s.
    /// assert!((s.period() - 3.0).abs() < 1e-12);
    /// assert!(s.peak_velocity()[0] <= 0.5 + 1e-12);
    /// # Ok::<(), trajectory::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for lengths that differ from the limits' or
    /// non-finite positions.
    pub fn synchronised(q0: &[f64], q1: &[f64], profile: Profile, limits: &Limits) -> Result<Self> {
        limits.check_len(q0.len())?;
        limits.check_len(q1.len())?;
        check_finite("q0", q0)?;
        check_finite("q1", q1)?;
        let period = (0..q0.len())
            .map(|j| {
                profile.shortest_period(q1[j] - q0[j], limits.velocity[j], limits.acceleration[j])
            })
            .fold(0.0, f64::max);
        if period == 0.0 {
            return Ok(Self::hold(q0, 0.0));
        }
        Self::rest_to_rest(q0, q1, profile, period)
    }

    /// Standing still at `q` for `period` seconds (zero allowed).
    #[must_use]
    pub fn hold(q: &[f64], period: f64) -> Self {
        Self {
            polys: q
                .iter()
                .map(|&v| Poly([v, 0.0, 0.0, 0.0, 0.0, 0.0]))
                .collect(),
            period: period.max(0.0),
        }
    }

    /// The common period, seconds.
    #[must_use]
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.polys.len()
    }

    /// Each joint's polynomial in `t` (seconds from the segment's start).
    #[must_use]
    pub fn polynomials(&self) -> &[Poly] {
        &self.polys
    }

    /// Writes positions, velocities and accelerations at `t` (clamped to
    /// `[0, period]`) into the three slices, which must have [`Self::dof`] entries.
    ///
    /// # Panics
    /// If a slice is shorter than [`Self::dof`].
    pub fn eval_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let t = t.clamp(0.0, self.period);
        for (j, p) in self.polys.iter().enumerate() {
            let c = &p.0;
            q[j] = p.eval(t);
            qd[j] = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
            qdd[j] = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        }
    }

    /// The state at `t` (clamped to `[0, period]`).
    #[must_use]
    pub fn state_at(&self, t: f64) -> State {
        let n = self.dof();
        let mut s = State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.eval_into(t, &mut s.q, &mut s.qd, &mut s.qdd);
        s
    }

    /// Each joint's largest `|q'|` over the segment (exact: at a root of `q''`).
    #[must_use]
    pub fn peak_velocity(&self) -> Vec<f64> {
        self.polys
            .iter()
            .map(|p| p.derivative().max_abs(self.period))
            .collect()
    }

    /// Each joint's largest `|q''|` over the segment (exact).
    #[must_use]
    pub fn peak_acceleration(&self) -> Vec<f64> {
        self.polys
            .iter()
            .map(|p| p.derivative().derivative().max_abs(self.period))
            .collect()
    }
}
