//! A small ray-casting RGB-D renderer: table-top scenes with a known target,
//! so the whole pipeline runs with no files (`grasp demo`) and can be scored
//! against the target's true volumetric centroid.
//!
//! Geometry, in the arm's base frame (z up): a table (a horizontal rectangle at
//! `table.height`), the floor (z = 0), and objects: upright cylinders, upright
//! boxes turned about z, spheres. Each pixel's ray is cast from the camera
//! centre; the nearest hit gives the object id, the camera-frame depth and a
//! Lambert-shaded colour with a fixed texture and sensor noise.
//!
//! Depth is corrupted the way structured-light and stereo sensors corrupt it:
//! Gaussian noise growing with distance, `sigma = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2`
//! (Nguyen, Izadi & Lovell, "Modeling Kinect sensor noise", 3DIMPVT 2012),
//! quantised to the depth unit; no reading at grazing angles and on 1 % of the
//! pixels at random; at depth edges, 40 % of the pixels have no reading and
//! 30 % are "flying pixels" mixing the two surfaces' depths. All noise is a
//! hash of the pixel and the scene's seed: the same scene renders the same.

use image::{ImageBuffer, Luma, Rgb, RgbImage};
use nalgebra::{Point3, Vector3};

use crate::camera::Camera;
use crate::error::{Error, Result};

/// Largest image [`SceneSpec::render`] makes, pixels (4096 x 4096).
pub const MAX_RENDER_PIXELS: u64 = 4096 * 4096;

/// A 16-bit depth image (0 = no reading).
pub type DepthImage = ImageBuffer<Luma<u16>, Vec<u16>>;

/// A solid of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// An upright cylinder (axis along z).
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Height, metres.
        height: f64,
    },
    /// An upright box turned by `yaw` about z.
    Box {
        /// Half sizes along its own x, y, z, metres.
        half: Vector3<f64>,
        /// Turn about z, radians.
        yaw: f64,
    },
    /// A ball.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
}

/// An object: a shape at a place, with a colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// The shape.
    pub shape: Shape,
    /// Its volumetric centre, base frame.
    pub centre: Point3<f64>,
    /// Albedo, RGB.
    pub colour: [u8; 3],
}

impl Object {
    /// An upright cylinder standing on a surface at height `z0`.
    #[must_use]
    pub fn cylinder_on(x: f64, y: f64, z0: f64, radius: f64, height: f64, colour: [u8; 3]) -> Self {
        Self {
            shape: Shape::Cylinder { radius, height },
            centre: Point3::new(x, y, z0 + 0.5 * height),
            colour,
        }
    }

    /// An upright box standing on a surface at height `z0`.
    #[must_use]
    pub fn box_on(x: f64, y: f64, z0: f64, size: Vector3<f64>, yaw: f64, colour: [u8; 3]) -> Self {
        Self {
            shape: Shape::Box {
                half: size * 0.5,
                yaw,
            },
            centre: Point3::new(x, y, z0 + 0.5 * size.z),
            colour,
        }
    }

    /// A ball resting on a surface at height `z0`.
    #[must_use]
    pub fn sphere_on(x: f64, y: f64, z0: f64, radius: f64, colour: [u8; 3]) -> Self {
        Self {
            shape: Shape::Sphere { radius },
            centre: Point3::new(x, y, z0 + radius),
            colour,
        }
    }

    /// The object's height (its vertical extent), metres.
    #[must_use]
    pub fn height(&self) -> f64 {
        match self.shape {
            Shape::Cylinder { height, .. } => height,
            Shape::Box { half, .. } => 2.0 * half.z,
            Shape::Sphere { radius } => 2.0 * radius,
        }
    }

    /// Nearest hit of the ray `o + t d` with `t > 0`: `(t, outward normal)`.
    fn hit(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
        let c = self.centre;
        match self.shape {
            Shape::Sphere { radius } => {
                let oc = o - c;
                let (a, b, k) = (d.dot(d), oc.dot(d), oc.dot(&oc) - radius * radius);
                let disc = b * b - a * k;
                if disc < 0.0 {
                    return None;
                }
                let t = (-b - disc.sqrt()) / a;
                (t > 1e-9).then(|| (t, ((o + d * t) - c) / radius))
            }
            Shape::Cylinder { radius, height } => {
                let (z0, z1) = (c.z - 0.5 * height, c.z + 0.5 * height);
                let mut best: Option<(f64, Vector3<f64>)> = None;
                let mut take = |t: f64, n: Vector3<f64>| {
                    if t > 1e-9 && best.is_none_or(|(bt, _)| t < bt) {
                        best = Some((t, n));
                    }
                };
                // Side: |(o + t d - c)_xy| = r.
                let (ox, oy) = (o.x - c.x, o.y - c.y);
                let a = d.x * d.x + d.y * d.y;
                if a > 0.0 {
                    let b = ox * d.x + oy * d.y;
                    let k = ox * ox + oy * oy - radius * radius;
                    let disc = b * b - a * k;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / a;
                        let z = o.z + t * d.z;
                        if (z0..=z1).contains(&z) {
                            take(t, Vector3::new(ox + t * d.x, oy + t * d.y, 0.0) / radius);
                        }
                    }
                }
                // Caps.
                if d.z != 0.0 {
                    for (zc, nz) in [(z1, 1.0), (z0, -1.0)] {
                        let t = (zc - o.z) / d.z;
                        let (x, y) = (ox + t * d.x, oy + t * d.y);
                        if x * x + y * y <= radius * radius {
                            take(t, Vector3::new(0.0, 0.0, nz));
                        }
                    }
                }
                best
            }
            Shape::Box { half, yaw } => {
                let (s, co) = yaw.sin_cos();
                let to_local =
                    |v: Vector3<f64>| Vector3::new(co * v.x + s * v.y, -s * v.x + co * v.y, v.z);
                let (lo, ld) = (to_local(o - c), to_local(*d));
                let (mut t_in, mut t_out, mut axis_in) = (f64::NEG_INFINITY, f64::INFINITY, 0usize);
                let mut sign_in = 1.0;
                for ax in 0..3 {
                    if ld[ax].abs() < 1e-15 {
                        if lo[ax].abs() > half[ax] {
                            return None;
                        }
                        continue;
                    }
                    let (t1, t2) = ((-half[ax] - lo[ax]) / ld[ax], (half[ax] - lo[ax]) / ld[ax]);
                    let (ta, tb) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
                    if ta > t_in {
                        t_in = ta;
                        axis_in = ax;
                        sign_in = if ld[ax] > 0.0 { -1.0 } else { 1.0 };
                    }
                    t_out = t_out.min(tb);
                }
                if t_in > t_out || t_in <= 1e-9 {
                    return None;
                }
                let mut ln = Vector3::zeros();
                ln[axis_in] = sign_in;
                let n = Vector3::new(co * ln.x - s * ln.y, s * ln.x + co * ln.y, ln.z);
                Some((t_in, n))
            }
        }
    }
}

/// The table: a horizontal rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Height of its top, metres.
    pub height: f64,
    /// Centre of the top (x, y).
    pub centre: (f64, f64),
    /// Half sizes along x and y.
    pub half: (f64, f64),
    /// Albedo.
    pub colour: [u8; 3],
}

/// A scene to render.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// The camera (its size, intrinsics, depth scale and pose).
    pub camera: Camera,
    /// The table.
    pub table: Table,
    /// The objects on it.
    pub objects: Vec<Object>,
    /// Index of the target in `objects`.
    pub target: usize,
    /// Direction towards the light, base frame.
    pub light: Vector3<f64>,
    /// Whether depth is corrupted by the sensor model (module docs).
    pub depth_noise: bool,
    /// Seed of the texture and noise.
    pub seed: u64,
}

/// A rendered frame and its ground truth.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// Colour.
    pub color: RgbImage,
    /// Depth, `camera.depth_scale` metres per unit.
    pub depth: DepthImage,
    /// Which object each pixel sees (`u32::MAX`: table, floor or nothing).
    pub ids: Vec<u32>,
    /// The target's true volumetric centroid, base frame (`None` when the
    /// scene's `target` is not one of its objects).
    pub target_centroid: Option<Point3<f64>>,
    /// The target's visible pixels' bounding box `(x, y, w, h)`, if any is visible.
    pub target_box: Option<(u32, u32, u32, u32)>,
}

const NONE: u32 = u32::MAX;

impl Rendered {
    /// The box an operator would draw round the target: its visible extent
    /// grown by `grow` (a fraction of its size) plus 2 pixels on every side,
    /// clipped to the image; `None` if the target is not visible.
    #[must_use]
    pub fn operator_box(&self, grow: f64) -> Option<grabcut::Rect> {
        let (x, y, w, h) = self.target_box?;
        let (iw, ih) = self.color.dimensions();
        let gx = (f64::from(w) * grow) as u32 + 2;
        let gy = (f64::from(h) * grow) as u32 + 2;
        let (x0, y0) = (x.saturating_sub(gx), y.saturating_sub(gy));
        Some(grabcut::Rect::new(
            x0,
            y0,
            (x + w + gx).min(iw) - x0,
            (y + h + gy).min(ih) - y0,
        ))
    }
}

/// A uniform number in [0, 1) from a hash of the inputs (SplitMix64 finaliser).
pub(crate) fn hash01(a: u64, b: u64, c: u64) -> f64 {
    let mut z = a
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(b.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(c.wrapping_mul(0x94D0_49BB_1331_11EB));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// What one ray sees before sensor noise.
#[derive(Debug, Clone, Copy)]
struct Hit {
    id: u32,
    z: f64,
    colour: [f64; 3],
    grazing: bool,
}

impl SceneSpec {
    fn cast(&self, u: u32, v: u32) -> Option<Hit> {
        let cam = &self.camera;
        let dc = Vector3::new(
            (f64::from(u) - cam.cx) / cam.fx,
            (f64::from(v) - cam.cy) / cam.fy,
            1.0,
        );
        let o = cam.centre_in_base();
        // With dc.z = 1, the ray parameter t is the camera-frame depth.
        let d = cam.base_from_camera.rotation * dc;
        // (ray parameter, normal, albedo, object id, texture coordinates)
        type Candidate = (f64, Vector3<f64>, [u8; 3], u32, (f64, f64));
        let mut best: Option<Candidate> = None;
        let mut consider = |t: f64, n: Vector3<f64>, col: [u8; 3], id: u32, tex: (f64, f64)| {
            if t > 1e-9 && best.is_none_or(|b| t < b.0) {
                best = Some((t, n, col, id, tex));
            }
        };
        for (i, ob) in self.objects.iter().enumerate() {
            if let Some((t, n)) = ob.hit(&o, &d) {
                let p = o + d * t;
                consider(t, n, ob.colour, i as u32, (p.x + p.z, p.y - p.z));
            }
        }
        if d.z != 0.0 {
            let tb = &self.table;
            let t = (tb.height - o.z) / d.z;
            let p = o + d * t;
            if (p.x - tb.centre.0).abs() <= tb.half.0 && (p.y - tb.centre.1).abs() <= tb.half.1 {
                consider(t, Vector3::z(), tb.colour, NONE, (p.x, p.y));
            }
            let t = -o.z / d.z;
            let p = o + d * t;
            consider(t, Vector3::z(), [90, 90, 95], NONE, (p.x, p.y));
        }
        let (t, n, col, id, (a, b)) = best?;
        let l = self.light.normalize();
        let shade = 0.35 + 0.65 * n.dot(&l).max(0.0);
        // A fixed fine texture (a few grey levels), the same for every frame.
        let cell = |x: f64| (x * 400.0).floor() as i64 as u64;
        let grain = hash01(cell(a), cell(b), 7) - 0.5;
        let colour = col.map(|c| f64::from(c) * shade + 10.0 * grain);
        let cos = (n.dot(&d) / d.norm()).abs();
        Some(Hit {
            id,
            z: t,
            colour,
            grazing: cos < 0.1,
        })
    }

    /// Renders colour, depth and truth (about 60 bytes a pixel while rendering).
    ///
    /// # Errors
    /// [`Error::TooLarge`] for a camera of more than [`MAX_RENDER_PIXELS`].
    pub fn render(&self) -> Result<Rendered> {
        let (w, h) = (self.camera.width, self.camera.height);
        let pixels = u64::from(w) * u64::from(h);
        if pixels > MAX_RENDER_PIXELS {
            return Err(Error::TooLarge {
                what: "the camera image to render",
                pixels,
                limit: MAX_RENDER_PIXELS,
            });
        }
        let row = |v: u32| -> Vec<Option<Hit>> { (0..w).map(|u| self.cast(u, v)).collect() };
        #[cfg(feature = "rayon")]
        let hits: Vec<Option<Hit>> = {
            use rayon::prelude::*;
            (0..h).into_par_iter().flat_map_iter(row).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let hits: Vec<Option<Hit>> = (0..h).flat_map(row).collect();
        let mut color = RgbImage::new(w, h);
        let mut depth = DepthImage::new(w, h);
        let mut ids = vec![NONE; (w * h) as usize];
        let seed = self.seed;
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                let rnd = |k: u64| hash01(seed, i as u64, k);
                let Some(hit) = hits[i] else {
                    color.put_pixel(u, v, Rgb([20, 20, 25]));
                    continue;
                };
                ids[i] = hit.id;
                if hit.id == self.target as u32 {
                    (x0, y0, x1, y1) = (x0.min(u), y0.min(v), x1.max(u), y1.max(v));
                }
                let c = hit
                    .colour
                    .map(|c| (c + 6.0 * (rnd(1) - 0.5)).round().clamp(0.0, 255.0) as u8);
                color.put_pixel(u, v, Rgb(c));
                let mut z = hit.z;
                if self.depth_noise {
                    // Largest depth jump to a 4-neighbour: an edge pixel.
                    let mut other = z;
                    for (du, dv) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                        let (nu, nv) = (i64::from(u) + du, i64::from(v) + dv);
                        if nu >= 0
                            && nv >= 0
                            && nu < i64::from(w)
                            && nv < i64::from(h)
                            && let Some(nh) = hits[(nv as u32 * w + nu as u32) as usize]
                            && (nh.z - z).abs() > (other - z).abs()
                        {
                            other = nh.z;
                        }
                    }
                    let edge = (other - z).abs() > 0.02;
                    if hit.grazing || rnd(2) < 0.01 || (edge && rnd(3) < 0.4) {
                        continue; // no reading
                    }
                    if edge && rnd(4) < 0.5 {
                        let f = rnd(5);
                        z = z + f * (other - z); // a flying pixel
                    }
                    let sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
                    // Box-Muller.
                    let g = (-2.0 * (1.0 - rnd(6)).ln()).sqrt()
                        * (std::f64::consts::TAU * rnd(7)).cos();
                    z += sigma * g;
                }
                let units = (z / self.camera.depth_scale).round();
                if units >= 1.0 && units <= f64::from(u16::MAX) {
                    depth.put_pixel(u, v, Luma([units as u16]));
                }
            }
        }
        let target_box = (x1 >= x0 && x0 != u32::MAX).then(|| (x0, y0, x1 - x0 + 1, y1 - y0 + 1));
        Ok(Rendered {
            color,
            depth,
            ids,
            target_centroid: self.objects.get(self.target).map(|o| o.centre),
            target_box,
        })
    }
}

/// A 640x480 camera (f = 600 px, millimetre depth) at `eye` looking at `look`.
fn vga_camera(eye: &Point3<f64>, look: &Point3<f64>) -> Camera {
    Camera::new(
        640,
        480,
        600.0,
        600.0,
        319.5,
        239.5,
        0.001,
        crate::camera::look_at(eye, look),
    )
    .expect("a 640x480 camera with f = 600 px is valid")
}

/// The demo scene, like the paper's: a green bottle on a table about 1 m in
/// front of the arm (its centroid at the paper's grasp point (1.02, 0.27, 0.12) m,
/// 0.10 m tall), a red box and a blue ball beside it, seen by a 640x480 camera on
/// the robot, above and behind the arm's base, looking down at the table.
#[must_use]
pub fn demo_scene() -> SceneSpec {
    let table_z = 0.07;
    let eye = Point3::new(0.15, -0.05, 0.85);
    let look = Point3::new(1.0, 0.2, 0.1);
    let camera = vga_camera(&eye, &look);
    SceneSpec {
        camera,
        table: Table {
            height: table_z,
            centre: (1.0, 0.1),
            half: (0.45, 0.6),
            colour: [160, 130, 95],
        },
        objects: vec![
            Object::cylinder_on(1.02, 0.27, table_z, 0.03, 0.10, [40, 140, 60]),
            Object::box_on(
                1.1,
                -0.05,
                table_z,
                Vector3::new(0.08, 0.06, 0.12),
                0.4,
                [170, 40, 40],
            ),
            Object::sphere_on(0.85, 0.45, table_z, 0.04, [50, 70, 170]),
        ],
        target: 0,
        light: Vector3::new(0.3, -0.4, 1.0),
        depth_noise: true,
        seed: 1,
    }
}

/// One of a family of varied table-top scenes (deterministic in `index`), for
/// evaluating the locator on many targets: the target is a cylinder, a box
/// (turned) or a ball, 0.8-1.2 m from the base within +-23 degrees of azimuth,
/// on a table 0-0.15 m high; the camera sits above and behind the base at a
/// varying place; two distractors stand on the table out of the camera's line
/// of sight to the target; every fourth target is
/// coloured close to the table, every fifth is partly hidden behind a lower
/// distractor.
#[must_use]
pub fn varied_scene(index: u64) -> SceneSpec {
    let r = |k: u64| hash01(index, 0xA11CE, k);
    let lerp = |k: u64, a: f64, b: f64| a + (b - a) * r(k);
    let table_z = lerp(1, 0.0, 0.15);
    let table_colour = [
        (120.0 + 60.0 * r(2)) as u8,
        (100.0 + 50.0 * r(3)) as u8,
        (70.0 + 40.0 * r(4)) as u8,
    ];
    let (dist, az) = (lerp(5, 0.8, 1.2), lerp(6, -0.4, 0.4));
    let (tx, ty) = (dist * az.cos(), dist * az.sin());
    let similar = index % 4 == 3;
    let colour = if similar {
        table_colour.map(|c| (f64::from(c) + lerp(7, -12.0, 12.0)).clamp(0.0, 255.0) as u8)
    } else {
        let hue = r(8) * 6.0;
        let (a, b) = (200.0, 40.0);
        let f = hue.fract();
        let c = match hue as u32 {
            0 => [a, b + (a - b) * f, b],
            1 => [a - (a - b) * f, a, b],
            2 => [b, a, b + (a - b) * f],
            3 => [b, a - (a - b) * f, a],
            4 => [b + (a - b) * f, b, a],
            _ => [a, b, a - (a - b) * f],
        };
        c.map(|v| v as u8)
    };
    let target = match index % 3 {
        0 => Object::cylinder_on(
            tx,
            ty,
            table_z,
            lerp(9, 0.025, 0.045),
            lerp(10, 0.08, 0.2),
            colour,
        ),
        1 => Object::box_on(
            tx,
            ty,
            table_z,
            Vector3::new(
                lerp(9, 0.04, 0.09),
                lerp(10, 0.04, 0.09),
                lerp(11, 0.06, 0.18),
            ),
            lerp(12, 0.0, std::f64::consts::PI),
            colour,
        ),
        _ => Object::sphere_on(tx, ty, table_z, lerp(9, 0.03, 0.05), colour),
    };
    let eye = Point3::new(
        lerp(13, 0.05, 0.3),
        lerp(14, -0.25, 0.25),
        table_z + lerp(15, 0.6, 0.9),
    );
    let look = Point3::new(
        tx + lerp(16, -0.05, 0.05),
        ty + lerp(17, -0.05, 0.05),
        table_z,
    );
    let camera = vga_camera(&eye, &look);
    let mut objects = vec![target];
    // Two distractors 0.15-0.3 m from the target, kept out of the camera's line
    // of sight to it (occlusion is what every fifth scene adds, on purpose).
    let in_sight = |x: f64, y: f64| {
        let (ex, ey) = (eye.x - tx, eye.y - ty);
        let along = ((x - tx) * ex + (y - ty) * ey) / (ex * ex + ey * ey);
        let (px, py) = (tx + along * ex, ty + along * ey);
        along > 0.0 && (x - px).hypot(y - py) < 0.12
    };
    for k in 0..2u64 {
        let rad = lerp(22 + k, 0.15, 0.3);
        let mut ang = lerp(20 + k, 0.0, std::f64::consts::TAU);
        for _ in 0..8 {
            if !in_sight(tx + rad * ang.cos(), ty + rad * ang.sin()) {
                break;
            }
            ang += 0.8;
        }
        let (x, y) = (tx + rad * ang.cos(), ty + rad * ang.sin());
        let col = [
            (255.0 * r(24 + k)) as u8,
            (255.0 * r(26 + k)) as u8,
            (255.0 * r(28 + k)) as u8,
        ];
        objects.push(if k == 0 {
            Object::box_on(x, y, table_z, Vector3::new(0.07, 0.05, 0.1), ang, col)
        } else {
            Object::cylinder_on(x, y, table_z, 0.03, 0.14, col)
        });
    }
    if index % 5 == 4 {
        // A low box between the camera and the target, off to one side.
        let toward = Vector3::new(eye.x - tx, eye.y - ty, 0.0).normalize();
        let side = Vector3::new(-toward.y, toward.x, 0.0);
        let p = Point3::new(tx, ty, 0.0) + toward * 0.11 + side * 0.04;
        let h = 0.5 * target.height();
        objects.push(Object::box_on(
            p.x,
            p.y,
            table_z,
            Vector3::new(0.05, 0.05, h),
            0.3,
            [200, 200, 190],
        ));
    }
    SceneSpec {
        camera,
        table: Table {
            height: table_z,
            centre: (tx - 0.1, ty),
            half: (0.5, 0.6),
            colour: table_colour,
        },
        objects,
        target: 0,
        light: Vector3::new(lerp(30, -0.5, 0.5), lerp(31, -0.5, 0.5), 1.0),
        depth_noise: true,
        seed: index,
    }
}
