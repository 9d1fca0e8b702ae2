//! The grasp plan: start S -> pre-grasp P (joint-space polynomial, `approach`)
//! -> `pause` -> P -> E (Cartesian line, `descend`) -> `close` (gripper) ->
//! E -> P (the line reversed, `lift`), as one timeline of segments.
//!
//! P is `E - (d + raise) a`, with `a` the approach direction (straight down by
//! default, so `P = E + d z` as in the paper) and `raise` 0 unless obstacles
//! make the planner lift P (see [`Adjustment`]). Every join is at rest, so
//! positions and velocities are continuous across all joins; inside a segment
//! they are polynomials or a spline composed with a polynomial, C2 in time
//! except for the cubic's acceleration step at its two ends.
//!
//! Obstacles are checked for the approach at instants close enough that no
//! capsule end point moves more than its link's radius between two of them; the
//! distance needed is raised by half that motion (so a clear verdict holds
//! between the instants too). The descend and lift lines are checked the same
//! way, except that the last link (the gripper) may enter the target's box.

use kinematics::SerialChain;
use nalgebra::{Point3, Vector3};

use crate::collision::{ArmBody, CheckSet, Contact, Obstacle, segment_distance};
use crate::error::{Error, Result, check_finite};
use crate::limits::{DEFAULT_ACCELERATION, DEFAULT_VELOCITY, Limits, joint_name};
use crate::line::{LineRequest, LineSegment, ToolOrientation, solve_point};
use crate::poly::{JointSegment, Profile, State};

/// Most samples [`Plan::sample`] returns (10 million: ~1.2 GB for 6 joints).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Sample period at which [`plan_grasp`] validates its plan, seconds.
pub const VALIDATION_DT: f64 = 0.01;

/// Largest motion of any capsule end point between two collision checks, metres
/// (smaller if a link is thinner).
const MAX_CHECK_STEP: f64 = 0.01;

/// Which part of the grasp a segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SegmentKind {
    /// S -> P in joint space.
    Approach,
    /// At rest at P.
    Pause,
    /// P -> E along the line.
    Descend,
    /// At rest at E while the gripper closes.
    Close,
    /// E -> P along the line.
    Lift,
}

impl SegmentKind {
    /// The name used in PLAN.json (`../shared/DESIGN.md`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Approach => "approach",
            Self::Pause => "pause",
            Self::Descend => "descend",
            Self::Close => "close",
            Self::Lift => "lift",
        }
    }
}

/// How a segment moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Polynomials in joint space (a hold is a constant polynomial).
    Joint(JointSegment),
    /// A straight tool line.
    Line(LineSegment),
}

impl Motion {
    fn period(&self) -> f64 {
        match self {
            Self::Joint(s) => s.period(),
            Self::Line(l) => l.period(),
        }
    }

    fn eval_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match self {
            Self::Joint(s) => s.eval_into(t, q, qd, qdd),
            Self::Line(l) => l.eval_into(t, q, qd, qdd),
        }
    }
}

/// One timed segment of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// What it is.
    pub kind: SegmentKind,
    /// Start, seconds from the plan's start.
    pub t0: f64,
    /// End.
    pub t1: f64,
    /// The motion, with its own time starting at 0.
    pub motion: Motion,
}

/// A change the planner made to get clear of obstacles.
#[derive(Debug, Clone, PartialEq)]
pub enum Adjustment {
    /// P was lifted by `by` metres along the approach because at the planned
    /// height the approach brought `contact.link` too close to `contact.obstacle`.
    RaisedPreGrasp {
        /// How far above `E + d z`, metres.
        by: f64,
        /// The contact that made it necessary (at the lower height).
        contact: Contact,
    },
}

/// The grasp to plan.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspTarget {
    /// E, the grasp point, base frame, metres.
    pub position: Vector3<f64>,
    /// d, the target's height: P lies d before E along the approach, metres (> 0).
    pub height: f64,
    /// The tool's orientation during the descent.
    pub orientation: ToolOrientation,
}

/// Planner settings; start from `Default`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlanOptions {
    /// The approach's shape (the paper's cubic by default).
    pub profile: Profile,
    /// The approach's period, seconds; `None`: the shortest the limits allow.
    pub approach_period: Option<f64>,
    /// Rest at P, seconds (0.5).
    pub pause: f64,
    /// The descent's (and lift's) period; `None`: the shortest the limits allow.
    pub descend_period: Option<f64>,
    /// Rest at E while the gripper closes, seconds (1.0).
    pub close: f64,
    /// IK points on the descent line, ends included (20).
    pub points: usize,
    /// Motion limits; `None`: the chain's position limits with
    /// [`DEFAULT_VELOCITY`] and [`DEFAULT_ACCELERATION`].
    pub limits: Option<Limits>,
    /// Tool speed limit along the line, m/s (0.1).
    pub tool_speed: f64,
    /// Tool acceleration limit along the line, m/s^2 (0.25).
    pub tool_acceleration: f64,
    /// Largest distance of the tool from the line, metres (1e-4).
    pub line_tolerance: f64,
    /// The arm's capsules; `None`: 0.04 m on every link.
    pub body: Option<ArmBody>,
    /// Extra distance kept from obstacles, metres (0.005).
    pub margin: f64,
    /// How far P may be raised to clear obstacles, metres (0.3), in steps of
    /// [`Self::raise_step`].
    pub max_raise: f64,
    /// Raise step, metres (0.05).
    pub raise_step: f64,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            profile: Profile::Cubic,
            approach_period: None,
            pause: 0.5,
            descend_period: None,
            close: 1.0,
            points: 20,
            limits: None,
            tool_speed: 0.1,
            tool_acceleration: 0.25,
            line_tolerance: 1e-4,
            body: None,
            margin: 0.005,
            max_raise: 0.3,
            raise_step: 0.05,
        }
    }
}

/// The obstacles of a grasp scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The obstacles, in an order that error messages refer to.
    pub obstacles: Vec<Obstacle>,
    /// Index in `obstacles` of the target itself: the gripper may enter it on
    /// the way down.
    pub target: Option<usize>,
}

/// A planned grasp: the timeline of segments and what the planner decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    joints: Vec<String>,
    segments: Vec<Segment>,
    /// The pre-grasp point P actually used, base frame.
    pub pre_grasp: Vector3<f64>,
    /// The grasp point E.
    pub grasp: Vector3<f64>,
    /// Joints at P.
    pub q_pre_grasp: Vec<f64>,
    /// Joints at E.
    pub q_grasp: Vec<f64>,
    /// Changes made to clear obstacles.
    pub adjustments: Vec<Adjustment>,
}

/// Samples of a plan at a fixed period: flat row-major arrays of `dof` columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Number of joints.
    pub dof: usize,
    /// Sample times, seconds.
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// Index into [`Plan::segments`] of each sample.
    pub segment: Vec<usize>,
}

impl Samples {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Positions of sample `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[must_use]
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.dof..(i + 1) * self.dof]
    }

    /// Velocities of sample `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[must_use]
    pub fn qd(&self, i: usize) -> &[f64] {
        &self.qd[i * self.dof..(i + 1) * self.dof]
    }

    /// Accelerations of sample `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[must_use]
    pub fn qdd(&self, i: usize) -> &[f64] {
        &self.qdd[i * self.dof..(i + 1) * self.dof]
    }
}

/// What [`Plan::validate`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Largest position change across a join between segments (0 when exact).
    pub join_position_jump: f64,
    /// Largest velocity change across a join.
    pub join_velocity_jump: f64,
    /// Peak `|q'| / limit` over the samples (<= 1 within limits).
    pub velocity_ratio: f64,
    /// Peak `|q''| / limit`.
    pub acceleration_ratio: f64,
    /// Largest distance of the tool from the line P-E over descend and lift,
    /// with joints interpolated linearly between consecutive samples.
    pub line_deviation: f64,
}

impl Plan {
    /// Joint names.
    #[must_use]
    pub fn joints(&self) -> &[String] {
        &self.joints
    }

    /// The segments in time order.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total duration, seconds.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1)
    }

    /// Index of the segment holding time `t` (the later one at a join).
    fn segment_index(&self, t: f64) -> usize {
        self.segments.iter().rposition(|s| t >= s.t0).unwrap_or(0)
    }

    /// The state at `t` (clamped to the plan).
    #[must_use]
    pub fn state_at(&self, t: f64) -> State {
        let n = self.joints.len();
        let mut st = State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        let t = t.clamp(0.0, self.duration());
        let s = &self.segments[self.segment_index(t)];
        s.motion
            .eval_into(t - s.t0, &mut st.q, &mut st.qd, &mut st.qdd);
        st
    }

    /// Samples every `dt` seconds from 0, plus every segment's end (so joins
    /// and the final rest appear exactly): each segment contributes its start,
    /// its interior multiples of `dt`, and the plan's last instant closes the list.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] unless `dt` is positive and finite, or when it
    /// would give more than [`MAX_SAMPLES`] samples.
    pub fn sample(&self, dt: f64) -> Result<Samples> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidInput(format!(
                "the sample period must be positive and finite, got {dt}"
            )));
        }
        let count = self.duration() / dt;
        if count > MAX_SAMPLES as f64 {
            return Err(Error::InvalidInput(format!(
                "sampling {:.3} s every {dt} s gives {count:.0} samples, more than {MAX_SAMPLES}",
                self.duration()
            )));
        }
        let n = self.joints.len();
        let mut out = Samples {
            dof: n,
            t: Vec::new(),
            q: Vec::new(),
            qd: Vec::new(),
            qdd: Vec::new(),
            segment: Vec::new(),
        };
        let push = |out: &mut Samples, si: usize, t: f64| {
            let s = &self.segments[si];
            let base = out.q.len();
            out.q.resize(base + n, 0.0);
            out.qd.resize(base + n, 0.0);
            out.qdd.resize(base + n, 0.0);
            s.motion.eval_into(
                t - s.t0,
                &mut out.q[base..],
                &mut out.qd[base..],
                &mut out.qdd[base..],
            );
            out.t.push(t);
            out.segment.push(si);
        };
        for (si, s) in self.segments.iter().enumerate() {
            if s.t1 <= s.t0 && si + 1 < self.segments.len() {
                continue; // a zero-length segment: its instant is the next one's start
            }
            push(&mut out, si, s.t0);
            let first = (s.t0 / dt).floor() as u64 + 1;
            let mut k = first;
            loop {
                let t = k as f64 * dt;
                if t >= s.t1 - 1e-9 * dt {
                    break;
                }
                push(&mut out, si, t);
                k += 1;
            }
        }
        let last = self.segments.len() - 1;
        push(&mut out, last, self.duration());
        Ok(out)
    }

    /// Checks the plan against `limits` on samples `dt` apart: positions within
    /// range, velocities and accelerations within limits (1e-9 relative slack),
    /// position and velocity continuous across every join, and the tool within
    /// `line_tolerance` of the line P-E during descend and lift, also between
    /// samples when joints are interpolated linearly.
    ///
    /// # Errors
    /// [`Error::LimitExceeded`] naming the joint and time; [`Error::OffLine`];
    /// [`Error::InvalidInput`] for a bad `dt` or limits of the wrong size.
    pub fn validate(
        &self,
        chain: &SerialChain,
        limits: &Limits,
        dt: f64,
        line_tolerance: f64,
    ) -> Result<Validation> {
        limits.check_len(self.joints.len())?;
        let samples = self.sample(dt)?;
        let mut v = Validation {
            join_position_jump: 0.0,
            join_velocity_jump: 0.0,
            velocity_ratio: 0.0,
            acceleration_ratio: 0.0,
            line_deviation: 0.0,
        };
        for w in self.segments.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let n = self.joints.len();
            let (mut qa, mut va, mut aa) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut qb, mut vb, mut ab) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            a.motion.eval_into(a.t1 - a.t0, &mut qa, &mut va, &mut aa);
            b.motion.eval_into(0.0, &mut qb, &mut vb, &mut ab);
            v.join_position_jump = v.join_position_jump.max(crate::line::max_step(&qa, &qb));
            v.join_velocity_jump = v.join_velocity_jump.max(crate::line::max_step(&va, &vb));
        }
        let exceed = |joint: usize, quantity: &'static str, value: f64, limit: f64, t: f64| {
            Error::LimitExceeded {
                joint: joint_name(&self.joints, joint),
                quantity,
                value,
                limit,
                t,
            }
        };
        for i in 0..samples.len() {
            let t = samples.t[i];
            limits.check_position(samples.q(i), &self.joints, t, 1e-9)?;
            for j in 0..samples.dof {
                let (vel, acc) = (samples.qd(i)[j].abs(), samples.qdd(i)[j].abs());
                let (vl, al) = (limits.velocity[j], limits.acceleration[j]);
                v.velocity_ratio = v.velocity_ratio.max(vel / vl);
                v.acceleration_ratio = v.acceleration_ratio.max(acc / al);
                if vel > vl * (1.0 + 1e-9) {
                    return Err(exceed(j, "velocity", vel, vl, t));
                }
                if acc > al * (1.0 + 1e-9) {
                    return Err(exceed(j, "acceleration", acc, al, t));
                }
            }
        }
        // The line, between samples too (joints linear between samples).
        let mut mid = vec![0.0; samples.dof];
        for i in 1..samples.len() {
            let kind = self.segments[samples.segment[i]].kind;
            if !matches!(kind, SegmentKind::Descend | SegmentKind::Lift)
                || samples.segment[i - 1] != samples.segment[i]
            {
                continue;
            }
            // The sample itself and the midpoint of the chord to the previous one
            // (where linear interpolation strays furthest).
            for (m, (a, b)) in mid
                .iter_mut()
                .zip(samples.q(i - 1).iter().zip(samples.q(i)))
            {
                *m = 0.5 * (a + b);
            }
            for q in [&mid[..], samples.q(i)] {
                let p = chain.fk(q)?.translation.vector;
                let d = segment_distance(&p, &self.pre_grasp, &self.grasp);
                v.line_deviation = v.line_deviation.max(d);
            }
        }
        if v.line_deviation > line_tolerance {
            return Err(Error::OffLine {
                segment: "descend",
                deviation: v.line_deviation,
                tolerance: line_tolerance,
            });
        }
        Ok(v)
    }
}

/// Plans the grasp of `target` from the joint configuration `start`, clear of
/// `scene` (module docs).
///
/// ```
/// use kinematics::SerialChain;
/// use nalgebra::Vector3;
/// use trajectory::{GraspTarget, PlanOptions, Scene, ToolOrientation, plan_grasp};
/// let arm = SerialChain::eod5();
/// let start = [0.0, -83.4f64.to_radians(), 110.6f64.to_radians(), -30f64.to_radians(), 0.0];
/// let target = GraspTarget {
///     position: Vector3::new(1.02, 0.27, 0.12),
///     height: 0.10,
///     orientation: ToolOrientation::default(),
/// };
/// let plan = plan_grasp(&arm, &start, &target, &Scene::default(), &PlanOptions::default())?;
/// let names: Vec<_> = plan.segments().iter().map(|s| s.kind.name()).collect();
/// assert_eq!(names, ["approach", "pause", "descend", "close", "lift"]);
/// let at_e = arm.fk(&plan.q_grasp)?.translation.vector;
/// assert!((at_e - target.position).norm() < 1e-9);
/// # Ok::<(), trajectory::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidInput`] for a non-finite target, a height that is not
/// positive, bad options or obstacles; [`Error::Kinematics`] for a start of the
/// wrong length or outside the joint limits; [`Error::Unreachable`] when P or a
/// point of the line has no IK solution; [`Error::BranchSwitch`] and
/// [`Error::OffLine`] from the line; [`Error::Collision`] when no allowed
/// raise of P clears the approach, or the descent itself collides;
/// [`Error::LimitExceeded`] when a given period is too short for the limits.
pub fn plan_grasp(
    chain: &SerialChain,
    start: &[f64],
    target: &GraspTarget,
    scene: &Scene,
    options: &PlanOptions,
) -> Result<Plan> {
    let limits = options
        .limits
        .clone()
        .unwrap_or_else(|| Limits::for_chain(chain, DEFAULT_VELOCITY, DEFAULT_ACCELERATION));
    limits.check_len(chain.dof())?;
    let body = options
        .body
        .clone()
        .unwrap_or_else(|| ArmBody::uniform(chain, 0.04));
    body.check(chain)?;
    check_options(options)?;
    chain.check_limits(start)?;
    check_finite("the grasp point", target.position.as_slice())?;
    if !(target.height.is_finite() && target.height > 0.0) {
        return Err(Error::InvalidInput(format!(
            "the target height d must be positive and finite, got {}",
            target.height
        )));
    }
    for o in &scene.obstacles {
        o.check()?;
    }
    if scene.target.is_some_and(|t| t >= scene.obstacles.len()) {
        return Err(Error::InvalidInput(
            "the scene's target index is not one of its obstacles".into(),
        ));
    }
    let approach_dir = target
        .orientation
        .approach
        .try_normalize(1e-12)
        .ok_or_else(|| Error::InvalidInput("the approach direction is zero".into()))?;
    let e = target.position;
    // Links that do not move (the mounting) are never checked: compare each link's
    // end points at the start and at the grasp.
    let q_e = solve_point(chain, &e, &target.orientation, start, 100).map_err(|reason| {
        Error::Unreachable {
            segment: "grasp",
            index: 0,
            position: e,
            reason,
        }
    })?;
    let p_start = ArmBody::joints_points(chain, start)?;
    let p_grasp = ArmBody::joints_points(chain, &q_e)?;
    let fixed: Vec<bool> = p_start
        .windows(2)
        .zip(p_grasp.windows(2))
        .map(|(a, b)| (a[0] - b[0]).norm() < 1e-9 && (a[1] - b[1]).norm() < 1e-9)
        .collect();
    // The gripper: the last link of non-zero length and the (empty) ones after it.
    let gripper = p_start
        .windows(2)
        .rposition(|w| (w[1] - w[0]).norm() > 1e-9)
        .unwrap_or(0);
    let checks = |allowed| CheckSet {
        obstacles: &scene.obstacles,
        body: &body,
        margin: options.margin,
        fixed: &fixed,
        allowed,
    };
    let mut adjustments = Vec::new();
    let mut raise = 0.0;
    loop {
        let p = e - approach_dir * (target.height + raise);
        let lifted = raise > 0.0;
        let q_p = solve_point(chain, &p, &target.orientation, start, 100).map_err(|reason| {
            Error::Unreachable {
                segment: "pre-grasp",
                index: 0,
                position: p,
                reason,
            }
        })?;
        // More points on a longer line, so the spacing stays that of the asked N.
        let points = if lifted {
            let grow = (target.height + raise) / target.height;
            (((options.points - 1) as f64 * grow).ceil() as usize + 1)
                .min(crate::line::MAX_LINE_POINTS.max(options.points))
        } else {
            options.points
        };
        let req = LineRequest {
            from: p,
            to: e,
            orientation: target.orientation,
            points,
            tolerance: options.line_tolerance,
            period: options.descend_period,
            tool_speed: options.tool_speed,
            tool_acceleration: options.tool_acceleration,
        };
        let descend = LineSegment::plan(chain, &req, &q_p, &limits, "descend")?;
        let approach = match options.approach_period {
            Some(t) => JointSegment::rest_to_rest(start, &q_p, options.profile, t)?,
            None => JointSegment::synchronised(start, &q_p, options.profile, &limits)?,
        };
        let approach = Motion::Joint(approach);
        let line = Motion::Line(descend.clone());
        // The descent (and so the lift) must be clear with the gripper allowed in
        // the target; the approach must be clear of everything.
        let gripper_in_target = scene.target.map(|t| (gripper, t));
        if let Some((c, t)) = first_contact_along(chain, &line, &checks(gripper_in_target))? {
            return Err(collision("descend", c, t));
        }
        match first_contact_along(chain, &approach, &checks(None))? {
            None => {
                let q_grasp = descend.state_at(descend.period()).q;
                let plan = assemble(
                    chain,
                    approach,
                    descend,
                    p,
                    e,
                    q_p,
                    q_grasp,
                    options,
                    adjustments,
                );
                plan.validate(chain, &limits, VALIDATION_DT, options.line_tolerance)?;
                return Ok(plan);
            }
            Some((c, t)) => {
                if raise + options.raise_step > options.max_raise + 1e-12 {
                    return Err(collision("approach", c, t));
                }
                raise += options.raise_step;
                adjustments.push(Adjustment::RaisedPreGrasp {
                    by: raise,
                    contact: c,
                });
            }
        }
    }
}

fn collision(segment: &'static str, c: Contact, t: f64) -> Error {
    Error::Collision {
        segment,
        link: c.link,
        obstacle: c.obstacle,
        distance: c.distance,
        clearance: c.clearance,
        t,
    }
}

fn check_options(o: &PlanOptions) -> Result<()> {
    let nonneg = |what: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidInput(format!(
                "{what} must be finite and >= 0, got {v}"
            )))
        }
    };
    nonneg("pause", o.pause)?;
    nonneg("close", o.close)?;
    nonneg("margin", o.margin)?;
    nonneg("max_raise", o.max_raise)?;
    // Each raise re-plans the line: at most 100 of them.
    if !(o.raise_step.is_finite() && o.raise_step > 0.0) || o.max_raise / o.raise_step > 100.0 {
        return Err(Error::InvalidInput(format!(
            "raise_step must be positive and at least max_raise / 100, got {} (max_raise {})",
            o.raise_step, o.max_raise
        )));
    }
    if let Some(t) = o.approach_period
        && !(t.is_finite() && t > 0.0)
    {
        return Err(Error::InvalidInput(format!(
            "the approach period must be positive and finite, got {t}"
        )));
    }
    Ok(())
}

/// The first contact along a motion, with the time into it, checked at
/// instants refined until no capsule end point moves more than the smallest
/// radius between two of them (module docs).
fn first_contact_along(
    chain: &SerialChain,
    motion: &Motion,
    checks: &CheckSet<'_>,
) -> Result<Option<(Contact, f64)>> {
    if checks.obstacles.is_empty() {
        return Ok(None);
    }
    let n = chain.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let period = motion.period();
    let min_radius = checks
        .body
        .radii
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(1e-3);
    let step_bound = min_radius.min(MAX_CHECK_STEP);
    let mut steps = 64usize;
    loop {
        let mut frames: Vec<Vec<Point3<f64>>> = Vec::with_capacity(steps + 1);
        for i in 0..=steps {
            motion.eval_into(period * i as f64 / steps as f64, &mut q, &mut qd, &mut qdd);
            frames.push(ArmBody::joints_points(chain, &q)?);
        }
        // moved[i]: largest end-point motion between instants i and i + 1.
        let moved: Vec<f64> = frames
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max)
            })
            .collect();
        let worst = moved.iter().copied().fold(0.0, f64::max);
        if worst <= step_bound || steps >= 1 << 14 {
            for (i, pts) in frames.iter().enumerate() {
                // Half the motion to either neighbour instant: what can happen in between.
                let before = if i > 0 { moved[i - 1] } else { 0.0 };
                let after = moved.get(i).copied().unwrap_or(0.0);
                if let Some(c) = checks.first_contact(pts, 0.5 * before.max(after)) {
                    return Ok(Some((c, period * i as f64 / steps as f64)));
                }
            }
            return Ok(None);
        }
        // Enough instants for the bound in one more pass (the motion between
        // instants shrinks in proportion), not a doubling at a time.
        steps = ((steps as f64 * worst / step_bound).ceil() as usize + 1).min(1 << 14);
    }
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    chain: &SerialChain,
    approach: Motion,
    descend: LineSegment,
    p: Vector3<f64>,
    e: Vector3<f64>,
    q_p: Vec<f64>,
    q_e: Vec<f64>,
    options: &PlanOptions,
    adjustments: Vec<Adjustment>,
) -> Plan {
    let lift = descend.reversed();
    let parts = [
        (SegmentKind::Approach, approach),
        (
            SegmentKind::Pause,
            Motion::Joint(JointSegment::hold(&q_p, options.pause)),
        ),
        (SegmentKind::Descend, Motion::Line(descend)),
        (
            SegmentKind::Close,
            Motion::Joint(JointSegment::hold(&q_e, options.close)),
        ),
        (SegmentKind::Lift, Motion::Line(lift)),
    ];
    let mut t = 0.0;
    let segments = parts
        .into_iter()
        .map(|(kind, motion)| {
            let t0 = t;
            t += motion.period();
            Segment {
                kind,
                t0,
                t1: t,
                motion,
            }
        })
        .collect();
    Plan {
        joints: chain.joints().iter().map(|j| j.name.clone()).collect(),
        segments,
        pre_grasp: p,
        grasp: e,
        q_pre_grasp: q_p,
        q_grasp: q_e,
        adjustments,
    }
}
