//! The crate's one error type.

use nalgebra::Vector3;

/// Everything that can go wrong when planning.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input that makes no sense: wrong length, not finite, negative duration...
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A segment would break a joint's position, velocity or acceleration limit.
    #[error("joint {joint} {quantity} {value:.6} exceeds its limit {limit:.6} at t = {t:.4} s")]
    LimitExceeded {
        /// Joint name.
        joint: String,
        /// `position`, `velocity` or `acceleration`.
        quantity: &'static str,
        /// The value reached (for position: how far outside the range).
        value: f64,
        /// The limit.
        limit: f64,
        /// When, seconds from the plan's start.
        t: f64,
    },
    /// A point of a Cartesian line (or the grasp itself) has no IK solution.
    #[error("{segment} point {index}, ({:.4}, {:.4}, {:.4}) m, is unreachable: {reason}", position.x, position.y, position.z)]
    Unreachable {
        /// The segment whose line holds the point (`descend`), or the point's
        /// name (`grasp` for E, `pre-grasp` for P).
        segment: &'static str,
        /// Which of the line's points (0 = its start).
        index: usize,
        /// The point, base frame.
        position: Vector3<f64>,
        /// What the IK said.
        reason: String,
    },
    /// Consecutive points of a Cartesian line have IK solutions on different
    /// branches: the joints would jump instead of moving continuously.
    #[error("the joints jump by {jump:.4} rad between points {index} and {} of the {segment} line (an IK branch switch)", index + 1)]
    BranchSwitch {
        /// The segment.
        segment: &'static str,
        /// The first of the two points.
        index: usize,
        /// The largest joint change that did not shrink under refinement, radians.
        jump: f64,
    },
    /// The tool leaves the straight line by more than the tolerance between IK
    /// points: more points are needed.
    #[error(
        "the {segment} path leaves the straight line by {deviation:.3e} m (tolerance {tolerance:.1e} m): use more points"
    )]
    OffLine {
        /// The segment.
        segment: &'static str,
        /// The largest distance from the line, metres.
        deviation: f64,
        /// The tolerance, metres.
        tolerance: f64,
    },
    /// A link of the arm would enter an obstacle and no adjustment helped.
    #[error(
        "link {link} would come within {distance:.4} m of obstacle {obstacle} (needs {clearance:.4} m) at t = {t:.3} s of the {segment} segment"
    )]
    Collision {
        /// The segment.
        segment: &'static str,
        /// Link index (0 = from the base to the first joint's frame).
        link: usize,
        /// Obstacle index, in the order given.
        obstacle: usize,
        /// Distance from the link's axis to the obstacle, metres.
        distance: f64,
        /// The link's radius plus the margin, metres.
        clearance: f64,
        /// Time into the segment, seconds.
        t: f64,
    },
    /// The arm model rejected an input (wrong joint count, out of limits...).
    #[error(transparent)]
    Kinematics(#[from] kinematics::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `Err(InvalidInput)` unless every value is finite.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::InvalidInput(format!("{what} is not finite")))
    }
}

/// `v > 0`, false for NaN (clearer than `!(v <= 0.0)`).
pub(crate) fn is_positive(v: f64) -> bool {
    v > 0.0
}
