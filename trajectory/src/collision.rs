//! The arm as capsules, the scene as simple solids, and the distance between them.
//!
//! Link `k` of a chain is the capsule around the segment from the origin of
//! frame `k` to that of frame `k + 1` (frame 0 = the base, the last = the tool
//! point), with a radius per link. Obstacles are the support (a half-space: the
//! table and everything under it), boxes (the target: centre, half extents, yaw
//! about the vertical) and spheres (e.g. downsampled depth points).
//!
//! Distances are exact: segment to half-space and to sphere in closed form;
//! segment to box by a golden-section search along the segment (the distance
//! to a convex set is a convex function of the position along a segment), to
//! about 1e-12 of the segment's length. Inside a box the distance is 0.

use kinematics::SerialChain;
use nalgebra::{Point3, Vector3};

use crate::error::{Error, Result};

/// Something the arm must keep clear of.
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacle {
    /// Everything on the side of the plane opposite to `normal`: a table top
    /// through `point` with `normal` pointing up.
    HalfSpace {
        /// A point of the plane.
        point: Point3<f64>,
        /// Outward normal (any length > 0).
        normal: Vector3<f64>,
    },
    /// A box standing upright: `half_extents` along its own x, y, z, turned by
    /// `yaw` radians about the vertical.
    Box {
        /// Centre.
        centre: Point3<f64>,
        /// Half sizes, metres, all >= 0.
        half_extents: Vector3<f64>,
        /// Rotation about the base z axis, radians.
        yaw: f64,
    },
    /// A ball.
    Sphere {
        /// Centre.
        centre: Point3<f64>,
        /// Radius, metres, >= 0.
        radius: f64,
    },
}

impl Obstacle {
    /// Checks that the obstacle's numbers are finite and its sizes valid.
    ///
    /// # Errors
    /// [`Error::InvalidInput`].
    pub fn check(&self) -> Result<()> {
        let ok = match self {
            Self::HalfSpace { point, normal } => {
                point.iter().chain(normal.iter()).all(|v| v.is_finite()) && normal.norm() > 1e-12
            }
            Self::Box {
                centre,
                half_extents,
                yaw,
            } => {
                centre.iter().all(|v| v.is_finite())
                    && half_extents.iter().all(|v| v.is_finite() && *v >= 0.0)
                    && yaw.is_finite()
            }
            Self::Sphere { centre, radius } => {
                centre.iter().all(|v| v.is_finite()) && radius.is_finite() && *radius >= 0.0
            }
        };
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidInput(format!("obstacle {self:?}")))
        }
    }

    /// A cheap lower bound on [`Self::distance_to_segment`]: for a box, the
    /// distance to its circumscribed ball; exact for the others.
    fn bounding_distance(&self, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        match self {
            Self::Box {
                centre,
                half_extents,
                ..
            } => point_segment_distance(centre, a, b) - half_extents.norm(),
            _ => self.distance_to_segment(a, b),
        }
    }

    /// The distance from the segment `a`-`b` to the obstacle (negative: inside,
    /// for the half-space and sphere; 0 inside a box).
    #[must_use]
    pub fn distance_to_segment(&self, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        match self {
            Self::HalfSpace { point, normal } => {
                let n = normal.normalize();
                n.dot(&(a - point)).min(n.dot(&(b - point)))
            }
            Self::Sphere { centre, radius } => point_segment_distance(centre, a, b) - radius,
            Self::Box {
                centre,
                half_extents,
                yaw,
            } => {
                let (s, c) = yaw.sin_cos();
                // Into the box frame: rotate by -yaw about z.
                let local = |p: &Point3<f64>| {
                    let d = p - centre;
                    Vector3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)
                };
                let (la, lb) = (local(a), local(b));
                let dist = |u: f64| {
                    let p = la + (lb - la) * u;
                    Vector3::new(
                        (p.x.abs() - half_extents.x).max(0.0),
                        (p.y.abs() - half_extents.y).max(0.0),
                        (p.z.abs() - half_extents.z).max(0.0),
                    )
                    .norm()
                };
                // The distance to a convex set is convex along the segment: a
                // golden-section search finds its minimum.
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let (mut lo, mut hi) = (0.0f64, 1.0f64);
                for _ in 0..60 {
                    let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                    if dist(m1) <= dist(m2) {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                dist(0.5 * (lo + hi)).min(dist(0.0)).min(dist(1.0))
            }
        }
    }
}

/// Distance from `p` to the segment `a`-`b`.
fn point_segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    segment_distance(&p.coords, &a.coords, &b.coords)
}

/// Distance from `p` to the segment `a`-`b` (vectors from the origin).
pub(crate) fn segment_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// The arm's links as capsules: one radius per link (`dof + 1` links: base to
/// frame 1, ..., the last frame to the tool point).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmBody {
    /// Radius of each link's capsule, metres.
    pub radii: Vec<f64>,
}

impl ArmBody {
    /// Every link of `chain` with the same radius.
    #[must_use]
    pub fn uniform(chain: &SerialChain, radius: f64) -> Self {
        Self {
            radii: vec![radius; chain.dof() + 1],
        }
    }

    /// Checks the radii against the chain.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a count other than `dof + 1` or a negative or
    /// non-finite radius.
    pub fn check(&self, chain: &SerialChain) -> Result<()> {
        if self.radii.len() != chain.dof() + 1 {
            return Err(Error::InvalidInput(format!(
                "{} link radii for a chain of {} links",
                self.radii.len(),
                chain.dof() + 1
            )));
        }
        if self.radii.iter().any(|r| !r.is_finite() || *r < 0.0) {
            return Err(Error::InvalidInput(
                "link radii must be finite and >= 0".into(),
            ));
        }
        Ok(())
    }

    /// The capsules' axis end points at `q`: `dof + 2` points, base first.
    ///
    /// # Errors
    /// From [`SerialChain::fk_all`].
    pub fn joints_points(chain: &SerialChain, q: &[f64]) -> Result<Vec<Point3<f64>>> {
        let mut pts = vec![Point3::from(chain.base().translation.vector)];
        pts.extend(
            chain
                .fk_all(q)?
                .iter()
                .map(|f| Point3::from(f.translation.vector)),
        );
        Ok(pts)
    }
}

/// The closest approach found between a link and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Link index.
    pub link: usize,
    /// Obstacle index.
    pub obstacle: usize,
    /// Distance from the link's axis to the obstacle, metres.
    pub distance: f64,
    /// Radius plus margin: what the distance had to be.
    pub clearance: f64,
}

/// Which link / obstacle pairs to test at one configuration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CheckSet<'a> {
    pub(crate) obstacles: &'a [Obstacle],
    pub(crate) body: &'a ArmBody,
    pub(crate) margin: f64,
    /// Links that do not move over the plan (the mounting): never tested.
    pub(crate) fixed: &'a [bool],
    /// `(first, obstacle)`: links `first..` (the gripper) may touch that obstacle
    /// (the target, while descending onto it).
    pub(crate) allowed: Option<(usize, usize)>,
}

impl CheckSet<'_> {
    /// The first link / obstacle pair closer than its clearance at these capsule
    /// end points, shrinking each clearance by `slack` (used to absorb motion
    /// between two checked instants, see [`crate::plan`]).
    pub(crate) fn first_contact(&self, pts: &[Point3<f64>], slack: f64) -> Option<Contact> {
        for (link, w) in pts.windows(2).enumerate() {
            if self.fixed[link] {
                continue;
            }
            let r = self.body.radii[link];
            for (oi, o) in self.obstacles.iter().enumerate() {
                if self
                    .allowed
                    .is_some_and(|(first, o)| link >= first && o == oi)
                {
                    continue;
                }
                let clearance = r + self.margin;
                if o.bounding_distance(&w[0], &w[1]) >= clearance + slack {
                    continue; // cheaply clear
                }
                let d = o.distance_to_segment(&w[0], &w[1]);
                if d < clearance + slack {
                    return Some(Contact {
                        link,
                        obstacle: oi,
                        distance: d,
                        clearance,
                    });
                }
            }
        }
        None
    }
}
