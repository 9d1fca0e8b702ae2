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

/// One IK target of a targets file: its id (any JSON value), the base-frame
/// pose and the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct IkTarget {
    /// The target's id, as given (its index when absent).
    pub id: Value,
    /// The pose to reach.
    pub pose: Isometry3<f64>,
    /// The seed configuration (zeros when absent), checked against the arm.
    pub seed: Vec<f64>,
}

/// An IK targets file (`../shared/DESIGN.md`): `{"arm", "mode", "tolerance":
/// {"pos_m", "ori_rad"}, "targets": [{"id", "T", "q_seed"}]}`.
#[derive(Debug, Clone, PartialEq)]
pub struct IkTargets {
    /// The arm.
    pub arm: Arm,
    /// What to match (`mode`, or the arm's own `ik_mode`).
    pub mode: IkMode,
    /// Position tolerance, metres (1e-6 when absent).
    pub position_tolerance: f64,
    /// Orientation tolerance, radians (1e-6 when absent).
    pub orientation_tolerance: f64,
    /// The targets.
    pub targets: Vec<IkTarget>,
}

impl IkTargets {
    /// Parses a targets file.
    ///
    /// # Errors
    /// [`Error::Json`] naming what is missing or malformed (the arm, an unknown
    /// mode, a tolerance that is not positive and finite, a target's `T`);
    /// [`Error::JointCount`] / [`Error::NotFinite`] for a bad seed, prefixed by
    /// the target's id in the message of [`Error::Json`].
    pub fn from_json(doc: &Value) -> Result<Self> {
        let arm = Arm::from_json(
            doc.get("arm")
                .ok_or_else(|| err("targets file has no \"arm\""))?,
        )?;
        let mode = match doc.get("mode").and_then(Value::as_str) {
            None => arm.mode,
            Some("pose6d") => IkMode::Pose,
            Some("position+approach") => match arm.mode {
                IkMode::PositionAndAxis(a) => IkMode::PositionAndAxis(a),
                _ => IkMode::PositionAndAxis(ToolAxis::Z),
            },
            Some("position") => IkMode::Position,
            Some(other) => return Err(err(format!("unknown \"mode\" {other:?}"))),
        };
        let tol = doc.get("tolerance");
        let tolerance = |k: &str| -> Result<f64> {
            match tol.and_then(|t| t.get(k)) {
                None | Some(Value::Null) => Ok(1e-6),
                Some(x) => x
                    .as_f64()
                    .filter(|f| f.is_finite() && *f > 0.0)
                    .ok_or_else(|| err(format!("tolerance \"{k}\" must be a positive number"))),
            }
        };
        let (position_tolerance, orientation_tolerance) =
            (tolerance("pos_m")?, tolerance("ori_rad")?);
        let list = doc
            .get("targets")
            .and_then(Value::as_array)
            .ok_or_else(|| err("targets file has no \"targets\" list"))?;
        let mut targets = Vec::with_capacity(list.len());
        for (k, t) in list.iter().enumerate() {
            let id = t.get("id").cloned().unwrap_or_else(|| Value::from(k));
            let pose = pose_from_json(t.get("T").unwrap_or(&Value::Null))
                .map_err(|e| err(format!("target {id}: {e}")))?;
            let seed: Vec<f64> = match t.get("q_seed") {
                None | Some(Value::Null) => vec![0.0; arm.chain.dof()],
                Some(s) => s
                    .as_array()
                    .ok_or_else(|| err(format!("target {id}: \"q_seed\" must be a list")))?
                    .iter()
                    .map(|x| x.as_f64().unwrap_or(f64::NAN))
                    .collect(),
            };
            arm.chain
                .check(&seed)
                .map_err(|e| err(format!("target {id}: q_seed: {e}")))?;
            targets.push(IkTarget { id, pose, seed });
        }
        Ok(Self {
            arm,
            mode,
            position_tolerance,
            orientation_tolerance,
            targets,
        })
    }
}
