//! Serial chains: joints given by standard or modified Denavit-Hartenberg
//! parameters or by an origin and an axis (the URDF form), limits, base and tool;
//! forward kinematics of every link and the geometric Jacobian.
//!
//! Every link is `pre * motion(q) * post`: standard DH (`Rz(theta + offset)
//! Tz(d) Tx(a) Rx(alpha)`) has the motion first, modified DH (Craig: `Rx(alpha)
//! Tx(a) Rz(theta + offset) Tz(d)`) and the axis form have it last. The joint's
//! axis in the base frame is the rotation of everything before its motion applied
//! to its local axis, which gives the Jacobian's columns directly.

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Translation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};

/// Revolute or prismatic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotates about its axis (radians).
    Revolute,
    /// Slides along its axis (metres).
    Prismatic,
}

/// Where a joint sits in its link.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Standard DH: `Rz(theta + offset) Tz(d) Tx(a) Rx(alpha)`. A prismatic joint
    /// adds q to `d` (theta = offset).
    Dh {
        /// Offset along z.
        d: f64,
        /// Length along x.
        a: f64,
        /// Twist about x.
        alpha: f64,
        /// Added to the joint value.
        offset: f64,
    },
    /// Modified (Craig) DH: `Rx(alpha) Tx(a) Rz(theta + offset) Tz(d)`.
    ModifiedDh {
        /// Offset along z.
        d: f64,
        /// Length along x (a_{i-1}).
        a: f64,
        /// Twist about x (alpha_{i-1}).
        alpha: f64,
        /// Added to the joint value.
        offset: f64,
    },
    /// URDF form: `origin * motion(q about/along axis)`.
    Axis {
        /// The joint frame in its parent link.
        origin: Isometry3<f64>,
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
}

/// One joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Geometry.
    pub geometry: Geometry,
    /// Limits `(min, max)`, radians or metres.
    pub limits: (f64, f64),
}

/// A rigid transform kept as a rotation matrix and a translation: cheaper to
/// chain than quaternions in the inner loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub(crate) r: Matrix3<f64>,
    pub(crate) p: Vector3<f64>,
}

impl Frame {
    pub(crate) const IDENTITY: Self = Self {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub(crate) fn mul(&self, o: &Self) -> Self {
        Self {
            r: self.r * o.r,
            p: self.r * o.p + self.p,
        }
    }

    pub(crate) fn from_isometry(i: &Isometry3<f64>) -> Self {
        Self {
            r: *i.rotation.to_rotation_matrix().matrix(),
            p: i.translation.vector,
        }
    }

    pub(crate) fn to_isometry(self) -> Isometry3<f64> {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.r);
        Isometry3::from_parts(
            Translation3::from(self.p),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Rotation by `angle` about unit `axis` (Rodrigues).
    #[inline]
    fn rotation(axis: &Vector3<f64>, angle: f64) -> Self {
        let (s, c) = crate::trig::sin_cos(angle);
        let (x, y, z) = (axis.x, axis.y, axis.z);
        let t = 1.0 - c;
        Self {
            r: Matrix3::new(
                t * x * x + c,
                t * x * y - s * z,
                t * x * z + s * y,
                t * x * y + s * z,
                t * y * y + c,
                t * y * z - s * x,
                t * x * z - s * y,
                t * y * z + s * x,
                t * z * z + c,
            ),
            p: Vector3::zeros(),
        }
    }
}

/// A fixed transform of a link, in the form cheapest to apply.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fixed {
    /// The identity.
    None,
    /// `Rx(alpha) Tx(a)` (both DH forms), as `(cos alpha, sin alpha, a)`: 12
    /// multiplications to apply instead of a general product's 36.
    RxTx(f64, f64, f64),
    /// Any other.
    General(Frame),
}

impl Fixed {
    fn rx_tx(alpha: f64, a: f64) -> Self {
        if alpha == 0.0 && a == 0.0 {
            return Self::None;
        }
        let (sa, ca) = alpha.sin_cos();
        Self::RxTx(ca, sa, a)
    }

    /// `t = t * self`.
    #[inline]
    fn apply(&self, t: &mut Frame) {
        match *self {
            Self::None => {}
            Self::RxTx(ca, sa, a) => {
                let c0: Vector3<f64> = t.r.column(0).into();
                let c1: Vector3<f64> = t.r.column(1).into();
                let c2: Vector3<f64> = t.r.column(2).into();
                t.p += c0 * a;
                t.r.set_column(1, &(c1 * ca + c2 * sa));
                t.r.set_column(2, &(c2 * ca - c1 * sa));
            }
            Self::General(f) => *t = t.mul(&f),
        }
    }
}

/// A joint prepared for evaluation: `pre * motion(q) * post`, with the fixed
/// parts (and their sines and cosines) computed once.
#[derive(Debug, Clone, PartialEq)]
struct Link {
    pre: Fixed,
    /// Motion axis in the joint frame (`None`: the local z axis, the DH case).
    axis: Option<Vector3<f64>>,
    /// Constant added to the joint value (revolute), or the fixed angle
    /// (prismatic, DH forms).
    offset: f64,
    /// Fixed translation along the motion axis before the motion (DH `d`).
    d: f64,
    post: Fixed,
    kind: JointKind,
}

impl Link {
    fn new(j: &Joint) -> Self {
        let keep = |f: Frame| (f != Frame::IDENTITY).then_some(f);
        match &j.geometry {
            Geometry::Dh {
                d,
                a,
                alpha,
                offset,
            } => Self {
                pre: Fixed::None,
                axis: None,
                offset: *offset,
                d: *d,
                post: Fixed::rx_tx(*alpha, *a),
                kind: j.kind,
            },
            Geometry::ModifiedDh {
                d,
                a,
                alpha,
                offset,
            } => Self {
                pre: Fixed::rx_tx(*alpha, *a),
                axis: None,
                offset: *offset,
                d: *d,
                post: Fixed::None,
                kind: j.kind,
            },
            Geometry::Axis { origin, axis } => Self {
                pre: keep(Frame::from_isometry(origin)).map_or(Fixed::None, Fixed::General),
                axis: Some(*axis),
                offset: 0.0,
                d: 0.0,
                post: Fixed::None,
                kind: j.kind,
            },
        }
    }

    /// `t * motion(q)`, in place.
    #[inline]
    fn apply_motion(&self, t: &mut Frame, q: f64) {
        match self.axis {
            None => {
                // Rz(theta) Tz(d): mixes the first two columns, then moves along z.
                let (theta, d) = match self.kind {
                    JointKind::Revolute => (q + self.offset, self.d),
                    JointKind::Prismatic => (self.offset, self.d + q),
                };
                if theta != 0.0 {
                    let (s, c) = crate::trig::sin_cos(theta);
                    let c0: Vector3<f64> = t.r.column(0).into();
                    let c1: Vector3<f64> = t.r.column(1).into();
                    t.r.set_column(0, &(c0 * c + c1 * s));
                    t.r.set_column(1, &(c1 * c - c0 * s));
                }
                if d != 0.0 {
                    let z: Vector3<f64> = t.r.column(2).into();
                    t.p += z * d;
                }
            }
            Some(axis) => {
                let m = match self.kind {
                    JointKind::Revolute => Frame::rotation(&axis, q),
                    JointKind::Prismatic => Frame {
                        r: Matrix3::identity(),
                        p: axis * q,
                    },
                };
                *t = t.mul(&m);
            }
        }
    }
}

/// A serial arm: immutable, `Send + Sync`, no hidden state.
///
/// ```
/// use kinematics::SerialChain;
/// let arm = SerialChain::eod5();
/// // The paper's grasp configuration reaches its grasp point within 6 mm per axis.
/// let q = [15.0f64, -43.4, 75.6, -30.0, 0.0].map(f64::to_radians);
/// let p = arm.fk(&q)?.translation.vector;
/// assert!((p - nalgebra::Vector3::new(1.02, 0.27, 0.12)).amax() < 0.006);
/// # Ok::<(), kinematics::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SerialChain {
    name: String,
    joints: Vec<Joint>,
    links: Vec<Link>,
    base: Frame,
    tool: Frame,
}

/// Largest number of joints a chain may have (stack buffers in the solvers).
pub const MAX_JOINTS: usize = 16;

impl SerialChain {
    /// A chain from its joints, base and tool transforms.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for no joints, more than [`MAX_JOINTS`], a
    /// non-finite parameter, inverted limits or a zero axis.
    pub fn new(
        name: impl Into<String>,
        joints: Vec<Joint>,
        base: Isometry3<f64>,
        tool: Isometry3<f64>,
    ) -> Result<Self> {
        let bad = |reason: String| Err(Error::InvalidModel { reason });
        if joints.is_empty() || joints.len() > MAX_JOINTS {
            return bad(format!(
                "{} joints (1..={MAX_JOINTS} allowed)",
                joints.len()
            ));
        }
        let mut joints = joints;
        for j in &mut joints {
            let (lo, hi) = j.limits;
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return bad(format!("joint {}: limits [{lo}, {hi}]", j.name));
            }
            let finite = match &mut j.geometry {
                Geometry::Dh {
                    d,
                    a,
                    alpha,
                    offset,
                }
                | Geometry::ModifiedDh {
                    d,
                    a,
                    alpha,
                    offset,
                } => [*d, *a, *alpha, *offset].iter().all(|v| v.is_finite()),
                Geometry::Axis { origin, axis } => {
                    let n = axis.norm();
                    if n.is_nan() || n <= 1e-12 || !n.is_finite() {
                        return bad(format!("joint {}: zero axis", j.name));
                    }
                    *axis /= n;
                    origin.translation.vector.iter().all(|v| v.is_finite())
                }
            };
            if !finite {
                return bad(format!("joint {}: non-finite geometry", j.name));
            }
        }
        let links = joints.iter().map(Link::new).collect();
        Ok(Self {
            name: name.into(),
            joints,
            links,
            base: Frame::from_isometry(&base),
            tool: Frame::from_isometry(&tool),
        })
    }

    /// Where the chain is mounted: the base frame in the world.
    #[must_use]
    pub fn base(&self) -> Isometry3<f64> {
        self.base.to_isometry()
    }

    /// The chain's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The joints.
    #[must_use]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Whether both chains have the same base and tool transforms.
    pub(crate) fn has_same_mounting(&self, other: &Self) -> bool {
        self.base == other.base && self.tool == other.tool
    }

    /// Checks a joint vector's length and finiteness.
    ///
    /// # Errors
    /// [`Error::JointCount`], [`Error::NotFinite`].
    pub fn check(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.joints.len() {
            return Err(Error::JointCount {
                expected: self.joints.len(),
                found: q.len(),
            });
        }
        if q.iter().any(|v| !v.is_finite()) {
            return Err(Error::NotFinite {
                what: "a joint value",
            });
        }
        Ok(())
    }

    /// Checks that every joint value is within its limits.
    ///
    /// # Errors
    /// As [`SerialChain::check`], and [`Error::JointLimit`].
    pub fn check_limits(&self, q: &[f64]) -> Result<()> {
        self.check(q)?;
        for (j, &v) in self.joints.iter().zip(q) {
            if v < j.limits.0 || v > j.limits.1 {
                return Err(Error::JointLimit {
                    joint: j.name.clone(),
                    value: v,
                    min: j.limits.0,
                    max: j.limits.1,
                });
            }
        }
        Ok(())
    }

    /// Walks the chain: calls `visit(i, axis_in_base, origin_in_base, kind)` for
    /// each joint (the frame just before its motion) and returns the tool frame.
    #[inline]
    pub(crate) fn walk(
        &self,
        q: &[f64],
        visit: impl FnMut(usize, Vector3<f64>, Vector3<f64>, JointKind),
    ) -> Frame {
        self.walk_links(q, visit, |_, _| {})
    }

    /// [`SerialChain::walk`], also calling `link_done(i, frame)` with the frame
    /// after link i.
    #[inline]
    fn walk_links(
        &self,
        q: &[f64],
        mut visit: impl FnMut(usize, Vector3<f64>, Vector3<f64>, JointKind),
        mut link_done: impl FnMut(usize, &Frame),
    ) -> Frame {
        let mut t = self.base;
        for (i, (l, &qi)) in self.links.iter().zip(q).enumerate() {
            l.pre.apply(&mut t);
            let axis = match l.axis {
                None => t.r.column(2).into(),
                Some(a) => t.r * a,
            };
            visit(i, axis, t.p, l.kind);
            l.apply_motion(&mut t, qi);
            l.post.apply(&mut t);
            link_done(i, &t);
        }
        t.mul(&self.tool)
    }

    /// The tool frame without checks (for solvers that checked once).
    #[inline]
    pub(crate) fn fk_frame(&self, q: &[f64]) -> Frame {
        self.walk(q, |_, _, _, _| {})
    }

    /// The tool pose in the base frame: `base * prod links * tool`.
    ///
    /// # Errors
    /// [`Error::JointCount`], [`Error::NotFinite`].
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        self.check(q)?;
        Ok(self.fk_frame(q).to_isometry())
    }

    /// The frame of every link (after joint i's motion and its link), then the
    /// tool: `dof + 1` poses.
    ///
    /// # Errors
    /// As [`SerialChain::fk`].
    pub fn fk_all(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.check(q)?;
        let mut out = Vec::with_capacity(self.dof() + 1);
        let tool = self.walk_links(q, |_, _, _, _| {}, |_, t| out.push(t.to_isometry()));
        out.push(tool.to_isometry());
        Ok(out)
    }

    /// Fills `j` (6 x dof: linear velocity rows, then angular) with the geometric
    /// Jacobian at the tool point, in the base frame; returns the tool frame.
    #[inline]
    pub(crate) fn jacobian_frame(&self, q: &[f64], j: &mut [[f64; 6]; MAX_JOINTS]) -> Frame {
        // Each column holds the joint's axis and origin during the walk (the
        // tool point is known only at its end), then its velocities.
        let tool = self.walk(q, |i, z, o, _| j[i] = [z.x, z.y, z.z, o.x, o.y, o.z]);
        for (col, joint) in j.iter_mut().zip(&self.joints) {
            let z = Vector3::new(col[0], col[1], col[2]);
            let o = Vector3::new(col[3], col[4], col[5]);
            let (lin, ang) = match joint.kind {
                JointKind::Revolute => (z.cross(&(tool.p - o)), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            *col = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
        }
        tool
    }

    /// The geometric Jacobian at the tool point in the base frame: 6 x dof, rows
    /// (vx, vy, vz, wx, wy, wz).
    ///
    /// # Errors
    /// As [`SerialChain::fk`].
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.check(q)?;
        let mut cols = [[0.0; 6]; MAX_JOINTS];
        self.jacobian_frame(q, &mut cols);
        Ok(Matrix6xX::from_fn(self.dof(), |r, c| cols[c][r]))
    }
}
