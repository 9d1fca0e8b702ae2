//! The pinhole camera of a registered RGB-D sensor and where it sits on the robot.
//!
//! Frames (`../shared/DESIGN.md`): pixels `(u, v)` with the origin at the
//! top-left pixel's centre; the camera frame is OpenCV's optical frame (x right,
//! y down, z forward), the ray through `(u, v)` is `((u - cx) / fx, (v - cy) / fy, 1)`;
//! depth images hold the camera-frame z; `base_from_camera` maps camera-frame
//! points into the arm's base frame (z up).

use nalgebra::{Isometry3, Matrix3, Point2, Point3};

use crate::error::{Error, Result};

/// Intrinsics, image size, depth units and mounting of a depth camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
    /// Metres per depth unit (0.001 for millimetre PNGs).
    pub depth_scale: f64,
    /// Camera frame to the arm's base frame.
    pub base_from_camera: Isometry3<f64>,
}

impl Camera {
    /// A validated camera.
    ///
    /// ```
    /// use grasp::Camera;
    /// use nalgebra::{Isometry3, Point3};
    /// let cam = Camera::new(640, 480, 615.0, 615.0, 319.5, 239.5, 0.001, Isometry3::identity())?;
    /// let p = Point3::new(0.1, -0.05, 1.0);
    /// let px = cam.project(&p).unwrap();
    /// let back = cam.back_project(px.x, px.y, 1.0);
    /// assert!((back - p).norm() < 1e-12);
    /// # Ok::<(), grasp::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Camera`] naming the field: a zero size, focal lengths that are not
    /// positive and finite, a principal point outside the image, a depth scale
    /// that is not positive and finite, a non-finite transform.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        width: u32,
        height: u32,
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        depth_scale: f64,
        base_from_camera: Isometry3<f64>,
    ) -> Result<Self> {
        let c = Self {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            depth_scale,
            base_from_camera,
        };
        c.check()?;
        Ok(c)
    }

    /// Checks the fields (as [`Camera::new`]).
    ///
    /// # Errors
    /// As [`Camera::new`].
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Camera(m));
        if self.width == 0 || self.height == 0 {
            return bad(format!("image size {}x{}", self.width, self.height));
        }
        for (name, v) in [
            ("fx", self.fx),
            ("fy", self.fy),
            ("depth_scale", self.depth_scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} = {v} must be positive and finite"));
            }
        }
        // The principal point lies on the image (pixel centres span -0.5 .. size - 0.5).
        let inside = |c: f64, size: u32| c.is_finite() && c >= -0.5 && c <= f64::from(size) - 0.5;
        if !inside(self.cx, self.width) || !inside(self.cy, self.height) {
            return bad(format!(
                "principal point ({}, {}) is outside the {}x{} image",
                self.cx, self.cy, self.width, self.height
            ));
        }
        let t = self.base_from_camera.to_homogeneous();
        if t.iter().any(|v| !v.is_finite()) {
            return bad("base_from_camera is not finite".into());
        }
        Ok(())
    }

    /// The intrinsic matrix `K`.
    #[must_use]
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// The pixel `(u, v)` of a camera-frame point; `None` on or behind the camera
    /// plane (z <= 0) or for non-finite input. The pixel may lie outside the image.
    #[must_use]
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        (p.z > 0.0 && p.iter().all(|v| v.is_finite()))
            .then(|| Point2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The camera-frame point at pixel `(u, v)` with camera-frame depth `z`.
    #[must_use]
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> Point3<f64> {
        Point3::new((u - self.cx) / self.fx * z, (v - self.cy) / self.fy * z, z)
    }

    /// The camera's centre in the base frame.
    #[must_use]
    pub fn centre_in_base(&self) -> Point3<f64> {
        self.base_from_camera * Point3::origin()
    }
}

/// `base_from_camera` for a camera at `eye` looking at `target` (base frame, z
/// up), level: its x axis horizontal, y pointing down the image.
///
/// # Panics
/// Never; a camera looking straight up or down gets x along the base's -y.
#[must_use]
pub fn look_at(eye: &Point3<f64>, target: &Point3<f64>) -> Isometry3<f64> {
    use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
    let z = (target - eye)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let x = z
        .cross(&Vector3::z())
        .try_normalize(1e-9)
        .unwrap_or_else(|| -Vector3::y());
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

#[cfg(feature = "serde")]
mod json {
    use nalgebra::{Isometry3, Matrix3};
    use serde_json::Value;

    use super::Camera;
    use crate::error::{Error, Result};

    impl Camera {
        /// Parses camera.json (`../shared/DESIGN.md`): `width`, `height`, `fx`,
        /// `fy`, `cx`, `cy` (or `k`, 9 numbers row-major), `depth_scale`, and an
        /// optional `base_from_camera` 4x4 row-major (absent or null: identity).
        /// Unknown keys are ignored.
        ///
        /// ```
        /// let json = r#"{"width": 640, "height": 480, "k": [600, 0, 320, 0, 600, 240, 0, 0, 1], "depth_scale": 0.001}"#;
        /// let cam = grasp::Camera::from_json(&serde_json::from_str(json).unwrap())?;
        /// assert_eq!((cam.fx, cam.cy), (600.0, 240.0));
        /// # Ok::<(), grasp::Error>(())
        /// ```
        ///
        /// # Errors
        /// [`Error::Camera`] naming a missing, non-numeric or non-finite key, a `k`
        /// that is not 9 numbers of a pinhole matrix, or a transform that is not
        /// rigid; then as [`Camera::new`].
        pub fn from_json(v: &Value) -> Result<Self> {
            let bad = |m: String| Error::Camera(m);
            let num = |key: &str| -> Result<f64> {
                let x = v
                    .get(key)
                    .ok_or_else(|| bad(format!("missing \"{key}\"")))?;
                x.as_f64()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| bad(format!("\"{key}\" must be a finite number, got {x}")))
            };
            let size = |key: &str| -> Result<u32> {
                let f = num(key)?;
                if f >= 1.0 && f <= f64::from(u32::MAX) && f.fract() == 0.0 {
                    Ok(f as u32)
                } else {
                    Err(bad(format!(
                        "\"{key}\" must be a positive integer, got {f}"
                    )))
                }
            };
            let (width, height) = (size("width")?, size("height")?);
            let (fx, fy, cx, cy) = match v.get("k") {
                Some(k) => {
                    let k: Vec<f64> = k
                        .as_array()
                        .map(|a| a.iter().filter_map(Value::as_f64).collect())
                        .unwrap_or_default();
                    if k.len() != 9 || k.iter().any(|x| !x.is_finite()) {
                        return Err(bad("\"k\" must be 9 finite numbers (3x3 row-major)".into()));
                    }
                    let m = Matrix3::from_row_slice(&k);
                    if m[(0, 1)] != 0.0
                        || m[(1, 0)] != 0.0
                        || m.row(2).iter().ne([0.0, 0.0, 1.0].iter())
                    {
                        return Err(bad("\"k\" must be [fx 0 cx; 0 fy cy; 0 0 1]".into()));
                    }
                    (m[(0, 0)], m[(1, 1)], m[(0, 2)], m[(1, 2)])
                }
                None => (num("fx")?, num("fy")?, num("cx")?, num("cy")?),
            };
            let depth_scale = num("depth_scale")?;
            let base_from_camera = match v.get("base_from_camera") {
                None | Some(Value::Null) => Isometry3::identity(),
                Some(t) => kinematics::pose_from_json(t)
                    .map_err(|e| bad(format!("\"base_from_camera\": {e}")))?,
            };
            Self::new(width, height, fx, fy, cx, cy, depth_scale, base_from_camera)
        }
    }
}
