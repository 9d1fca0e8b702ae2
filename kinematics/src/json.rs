//! Loading an arm from `arm.json` (`../shared/DESIGN.md`; the entries of
//! `../shared/peers/kinematics/arms.json`), behind the `serde` feature.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use serde_json::Value;

use crate::chain::{Geometry, Joint, JointKind, SerialChain};
use crate::error::{Error, Result};
use crate::ik::{IkMode, ToolAxis};

fn err(msg: impl Into<String>) -> Error {
    Error::Json(msg.into())
}

fn num(v: &Value, key: &str, ctx: &str) -> Result<f64> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(0.0),
        Some(x) => x
            .as_f64()
            .filter(|f| f.is_finite())
            .ok_or_else(|| err(format!("{ctx}: \"{key}\" must be a finite number"))),
    }
}

/// A 4x4 row-major rigid transform (null or absent = identity).
pub(crate) fn transform(v: Option<&Value>, what: &str) -> Result<Isometry3<f64>> {
    let Some(v) = v.filter(|v| !v.is_null()) else {
        return Ok(Isometry3::identity());
    };
    let rows = v
        .as_array()
        .filter(|r| r.len() == 4)
        .ok_or_else(|| err(format!("{what}: expected a 4x4 list")))?;
    let mut m = [[0.0; 4]; 4];
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|r| r.len() == 4)
            .ok_or_else(|| err(format!("{what}: row {i} is not 4 numbers")))?;
        for (j, x) in row.iter().enumerate() {
            m[i][j] = x
                .as_f64()
                .filter(|f| f.is_finite())
                .ok_or_else(|| err(format!("{what}: entry ({i}, {j}) is not a finite number")))?;
        }
    }
    let r = Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    );
    if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-6
        || (r.determinant() - 1.0).abs() > 1e-6
    {
        return Err(err(format!("{what}: the rotation part is not a rotation")));
    }
    if m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(err(format!("{what}: the last row must be [0, 0, 0, 1]")));
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[0][3], m[1][3], m[2][3]),
        rot,
    ))
}

/// An arm read from arm.json: its chain and the IK mode it asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// The chain.
    pub chain: SerialChain,
    /// `pose6d` or `position+approach` (with its `approach_axis`).
    pub mode: IkMode,
}

/// Reads a 4x4 row-major rigid transform (as arm.json's `base` and the IK
/// targets' `T`); `null` is the identity.
///
/// # Errors
/// [`Error::Json`] if it is not a 4x4 list of finite numbers with a rotation part
/// and a last row `[0, 0, 0, 1]`.
pub fn pose_from_json(v: &Value) -> Result<Isometry3<f64>> {
    transform(Some(v), "pose")
}

impl Arm {
    /// Parses an arm.json object.
    ///
    /// ```
    /// let json = r#"{"name": "two-link", "dof": 2, "convention": "standard", "ik_mode": "pose6d",
    ///   "joints": [{"name": "a", "type": "revolute", "d": 0, "a": 1, "alpha": 0, "qlim": [-3, 3]},
    ///              {"name": "b", "type": "revolute", "d": 0, "a": 1, "alpha": 0, "qlim": [-3, 3]}]}"#;
    /// let arm = kinematics::Arm::from_json(&serde_json::from_str(json).unwrap())?;
    /// assert_eq!(arm.chain.dof(), 2);
    /// # Ok::<(), kinematics::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Json`] naming the key for missing or malformed fields (a dof that
    /// does not match the joints, an unknown convention, type or mode);
    /// [`Error::InvalidModel`] from [`SerialChain::new`].
    pub fn from_json(v: &Value) -> Result<Self> {
        let name = v
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or("arm")
            .to_owned();
        let joints_v = v
            .get("joints")
            .and_then(Value::as_array)
            .ok_or_else(|| err("missing \"joints\" list"))?;
        if let Some(dof) = v.get("dof") {
            let d = dof
                .as_u64()
                .ok_or_else(|| err("\"dof\" must be a non-negative integer"))?;
            if d as usize != joints_v.len() {
                return Err(err(format!(
                    "\"dof\" is {d} but {} joints are given",
                    joints_v.len()
                )));
            }
        }
        let convention = v
            .get("convention")
            .and_then(Value::as_str)
            .unwrap_or("standard");
        let modified = match convention {
            "standard" => false,
            "modified" => true,
            other => {
                return Err(err(format!(
                    "unknown \"convention\" {other:?} (standard or modified)"
                )));
            }
        };
        let mut joints = Vec::with_capacity(joints_v.len());
        for (i, j) in joints_v.iter().enumerate() {
            let jname = j
                .get("name")
                .and_then(Value::as_str)
                .map_or_else(|| format!("joint{i}"), str::to_owned);
            let ctx = format!("joint {jname}");
            let kind = match j.get("type").and_then(Value::as_str).unwrap_or("revolute") {
                "revolute" => JointKind::Revolute,
                "prismatic" => JointKind::Prismatic,
                other => return Err(err(format!("{ctx}: unknown \"type\" {other:?}"))),
            };
            let (d, a, alpha, offset) = (
                num(j, "d", &ctx)?,
                num(j, "a", &ctx)?,
                num(j, "alpha", &ctx)?,
                num(j, "theta_offset", &ctx)?,
            );
            let limits = match j.get("qlim") {
                None | Some(Value::Null) => (f64::NEG_INFINITY, f64::INFINITY),
                Some(l) => {
                    let l = l
                        .as_array()
                        .filter(|l| l.len() == 2)
                        .ok_or_else(|| err(format!("{ctx}: \"qlim\" must be [min, max]")))?;
                    let f = |x: &Value| {
                        x.as_f64()
                            .ok_or_else(|| err(format!("{ctx}: \"qlim\" entries must be numbers")))
                    };
                    (f(&l[0])?, f(&l[1])?)
                }
            };
            let geometry = if modified {
                Geometry::ModifiedDh {
                    d,
                    a,
                    alpha,
                    offset,
                }
            } else {
                Geometry::Dh {
                    d,
                    a,
                    alpha,
                    offset,
                }
            };
            joints.push(Joint {
                name: jname,
                kind,
                geometry,
                limits,
            });
        }
        let base = transform(v.get("base"), "base")?;
        let tool = transform(v.get("tool"), "tool")?;
        let chain = SerialChain::new(name, joints, base, tool)?;
        let axis = match v
            .get("approach_axis")
            .and_then(Value::as_str)
            .unwrap_or("z")
        {
            "x" => ToolAxis::X,
            "y" => ToolAxis::Y,
            "z" => ToolAxis::Z,
            other => return Err(err(format!("unknown \"approach_axis\" {other:?}"))),
        };
        let mode = match v.get("ik_mode").and_then(Value::as_str).unwrap_or("pose6d") {
            "pose6d" => IkMode::Pose,
            "position+approach" => IkMode::PositionAndAxis(axis),
            "position" => IkMode::Position,
            other => return Err(err(format!("unknown \"ik_mode\" {other:?}"))),
        };
        Ok(Self { chain, mode })
    }
}
