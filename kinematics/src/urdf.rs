//! Loading a chain from URDF (behind the `urdf` feature, with urdf-rs).
//!
//! A URDF describes a tree of links joined by joints; a chain is the path from
//! a base link to a tip link. Each movable joint (revolute, continuous,
//! prismatic) becomes a [`Geometry::Axis`] joint: `origin * motion(q)`. Fixed
//! joints are folded into their neighbours: before the first movable joint into
//! the chain's base transform, between two into the next joint's origin, after
//! the last into the tool transform. Continuous joints have no limits.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::chain::{Geometry, Joint, JointKind, SerialChain};
use crate::error::{Error, Result};

fn bad(reason: impl Into<String>) -> Error {
    Error::InvalidModel {
        reason: format!("URDF: {}", reason.into()),
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let (x, r) = (p.xyz.0, p.rpy.0);
    // URDF's rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
    Isometry3::from_parts(
        Translation3::new(x[0], x[1], x[2]),
        UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
    )
}

impl SerialChain {
    /// The chain of a URDF robot from `base` to `tip` (link names). Without
    /// `base`, the root link (the one no joint has as its child); without
    /// `tip`, the only leaf link below the base (an error if there are several).
    ///
    /// ```
    /// let urdf = r#"<robot name="two">
    ///   <link name="base"/><link name="l1"/><link name="l2"/>
    ///   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    ///     <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    ///     <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    ///   <joint name="tool" type="fixed"><parent link="l1"/><child link="l2"/>
    ///     <origin xyz="0.5 0 0" rpy="0 0 0"/></joint>
    /// </robot>"#;
    /// let arm = kinematics::SerialChain::from_urdf(urdf, None, None)?;
    /// assert_eq!(arm.dof(), 1);
    /// let p = arm.fk(&[std::f64::consts::FRAC_PI_2])?.translation.vector;
    /// assert!((p - nalgebra::Vector3::new(0.0, 0.5, 0.1)).norm() < 1e-12);
    /// # Ok::<(), kinematics::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidModel`] ("URDF: ...") for text that is not a URDF, an
    /// unknown base or tip link, no path between them, several leaves without a
    /// `tip`, a floating, planar or spherical joint on the path, a zero axis,
    /// inverted limits, or no movable joint at all.
    pub fn from_urdf(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| bad(e.to_string()))?;
        let joint_of_child = |link: &str| robot.joints.iter().find(|j| j.child.link == link);
        let has_link = |name: &str| robot.links.iter().any(|l| l.name == name);
        let base = match base {
            Some(b) if has_link(b) => b.to_owned(),
            Some(b) => return Err(bad(format!("no link {b:?}"))),
            None => robot
                .links
                .iter()
                .find(|l| joint_of_child(&l.name).is_none())
                .map(|l| l.name.clone())
                .ok_or_else(|| bad("no root link"))?,
        };
        let tip = match tip {
            Some(t) if has_link(t) => t.to_owned(),
            Some(t) => return Err(bad(format!("no link {t:?}"))),
            None => {
                let leaves: Vec<&str> = robot
                    .links
                    .iter()
                    .map(|l| l.name.as_str())
                    .filter(|l| !robot.joints.iter().any(|j| j.parent.link == *l))
                    .collect();
                match leaves[..] {
                    [one] => one.to_owned(),
                    [] => return Err(bad("no leaf link")),
                    _ => {
                        return Err(bad(format!(
                            "several leaf links ({}): name the tip",
                            leaves.join(", ")
                        )));
                    }
                }
            }
        };
        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut link = tip.clone();
        while link != base {
            let j = joint_of_child(&link)
                .ok_or_else(|| bad(format!("no path from {base:?} to {tip:?}")))?;
            if path.len() > robot.joints.len() {
                return Err(bad("the joints form a cycle"));
            }
            path.push(j);
            link = j.parent.link.clone();
        }
        path.reverse();
        let mut pending = Isometry3::identity();
        let mut chain_base = None;
        let mut joints = Vec::new();
        for j in path {
            let origin = pending * pose(&j.origin);
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(bad(format!(
                        "joint {:?} is {other:?}: not supported",
                        j.name
                    )));
                }
            };
            let limits = if j.joint_type == urdf_rs::JointType::Continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            // The first movable joint's leading fixed transforms become the base.
            let origin = if chain_base.is_none() {
                chain_base = Some(pending);
                pose(&j.origin)
            } else {
                origin
            };
            let a = j.axis.xyz.0;
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                geometry: Geometry::Axis {
                    origin,
                    axis: Vector3::new(a[0], a[1], a[2]),
                },
                limits,
            });
            pending = Isometry3::identity();
        }
        let base_pose = chain_base.ok_or_else(|| bad("no movable joint between base and tip"))?;
        Self::new(robot.name.clone(), joints, base_pose, pending)
    }
}
