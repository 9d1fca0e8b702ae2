//! Per-joint position, velocity and acceleration limits.
//!
//! Arm files (arm.json, DH tables) carry position limits only; the motion limits
//! default to [`DEFAULT_VELOCITY`] and [`DEFAULT_ACCELERATION`], the values the
//! peer benchmarks (Ruckig, TOPP-RA) use for the paper's arm, and can be set per
//! joint.

use kinematics::SerialChain;

use crate::error::{Error, Result, is_positive};

/// Default joint velocity limit, rad/s.
pub const DEFAULT_VELOCITY: f64 = 0.5;
/// Default joint acceleration limit, rad/s^2.
pub const DEFAULT_ACCELERATION: f64 = 1.0;

/// Limits of every joint, in the chain's order.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// `(min, max)` position, radians (metres for prismatic joints).
    pub position: Vec<(f64, f64)>,
    /// Largest `|q'|`, positive.
    pub velocity: Vec<f64>,
    /// Largest `|q''|`, positive.
    pub acceleration: Vec<f64>,
}

impl Limits {
    /// The same velocity and acceleration limit on `dof` joints, no position limits.
    #[must_use]
    pub fn uniform(dof: usize, velocity: f64, acceleration: f64) -> Self {
        Self {
            position: vec![(f64::NEG_INFINITY, f64::INFINITY); dof],
            velocity: vec![velocity; dof],
            acceleration: vec![acceleration; dof],
        }
    }

    /// The chain's position limits with uniform velocity and acceleration limits.
    #[must_use]
    pub fn for_chain(chain: &SerialChain, velocity: f64, acceleration: f64) -> Self {
        Self {
            position: chain.joints().iter().map(|j| j.limits).collect(),
            ..Self::uniform(chain.dof(), velocity, acceleration)
        }
    }

    /// Number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.velocity.len()
    }

    /// Checks that the three lists have `dof` entries and the motion limits are
    /// positive (infinity allowed) and the position ranges not inverted.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming the first problem.
    pub fn check_len(&self, dof: usize) -> Result<()> {
        if self.position.len() != dof
            || self.velocity.len() != dof
            || self.acceleration.len() != dof
        {
            return Err(Error::InvalidInput(format!(
                "limits for {} / {} / {} joints (position / velocity / acceleration), the motion has {dof}",
                self.position.len(),
                self.velocity.len(),
                self.acceleration.len()
            )));
        }
        for j in 0..dof {
            let (v, a, (lo, hi)) = (self.velocity[j], self.acceleration[j], self.position[j]);
            if !is_positive(v) || !is_positive(a) || lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::InvalidInput(format!(
                    "joint {j}: limits must be positive with min <= max, got velocity {v}, acceleration {a}, position [{lo}, {hi}]"
                )));
            }
        }
        Ok(())
    }

    /// `Err(LimitExceeded)` if `q` leaves the position limits by more than `slack`.
    ///
    /// # Errors
    /// [`Error::LimitExceeded`] with `value` = the distance outside.
    pub fn check_position(&self, q: &[f64], names: &[String], t: f64, slack: f64) -> Result<()> {
        for (j, (&v, &(lo, hi))) in q.iter().zip(&self.position).enumerate() {
            let out = (lo - v).max(v - hi);
            if out > slack || v.is_nan() {
                return Err(Error::LimitExceeded {
                    joint: joint_name(names, j),
                    quantity: "position",
                    value: out,
                    limit: if v < lo { lo } else { hi },
                    t,
                });
            }
        }
        Ok(())
    }
}

/// A joint's name, or its index when names are missing.
pub(crate) fn joint_name(names: &[String], j: usize) -> String {
    names.get(j).cloned().unwrap_or_else(|| format!("#{j}"))
}
