//! `plan`: the trajectory crate's grasp plan to the located target, with the
//! scene the depth image shows as obstacles: the target's box (the gripper may
//! enter it on the way down), the support plane, and the other depth points
//! that stand on the support (downsampled to balls): the paper's
//! "environmental obstacle information".

use kinematics::SerialChain;
use nalgebra::{Point3, Vector3};
use trajectory::{GraspTarget, Obstacle, Plan, PlanOptions, Scene, ToolOrientation, plan_grasp};

use crate::camera::Camera;
use crate::error::Result;
use crate::geometry::{base_point, depth_at, dilate};
use crate::locate::Located;
use crate::render::DepthImage;

/// How the depth image becomes obstacles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleParams {
    /// Pixel stride of the scan (4).
    pub stride: u32,
    /// Voxel size of the downsampling, metres (0.03).
    pub voxel: f64,
    /// Radius of each obstacle ball, metres (0.02).
    pub radius: f64,
    /// Points lower than this above the support are the support, metres (0.02).
    pub min_height: f64,
    /// At most this many balls, the nearest to the target first (300).
    pub max_points: usize,
    /// Points this close to the target's box count as the target's, metres (0.03).
    pub target_gap: f64,
}

impl Default for ObstacleParams {
    fn default() -> Self {
        Self {
            stride: 4,
            voxel: 0.03,
            radius: 0.02,
            min_height: 0.02,
            max_points: 300,
            target_gap: 0.03,
        }
    }
}

/// The obstacles of a located target's scene: `[target box, support, balls...]`
/// with the target's index.
#[must_use]
pub fn scene_of(
    located: &Located,
    camera: &Camera,
    depth: &DepthImage,
    params: &ObstacleParams,
) -> Scene {
    let g = &located.geometry;
    let (ha, hb) = g.footprint;
    let mut obstacles = vec![
        Obstacle::Box {
            centre: g.centroid,
            half_extents: Vector3::new(ha, hb, 0.5 * g.height),
            yaw: g.yaw,
        },
        Obstacle::HalfSpace {
            point: g.support.point,
            normal: g.support.normal,
        },
    ];
    // Other objects: depth points on the support, outside the (grown) target mask
    // and farther than `target_gap` from the target's box (closer points are its
    // own edges: flying pixels, the part the mask missed).
    let grown = dilate(&located.mask, 6);
    let (sy, cy) = g.yaw.sin_cos();
    let near_target = |p: &Point3<f64>| {
        let d = p - g.centroid;
        let (a, b) = (cy * d.x + sy * d.y, -sy * d.x + cy * d.y);
        a.abs() < ha + params.target_gap
            && b.abs() < hb + params.target_gap
            && d.z.abs() < 0.5 * g.height + params.target_gap
    };
    let mut voxels = std::collections::BTreeMap::new();
    let stride = params.stride.max(1);
    // Pixels all three images have (they are the camera's size when they come
    // from `locate`).
    let (w, h) = (
        camera.width.min(depth.width()).min(grown.width()),
        camera.height.min(depth.height()).min(grown.height()),
    );
    for v in (0..h).step_by(stride as usize) {
        for u in (0..w).step_by(stride as usize) {
            if grown.get_pixel(u, v).0[0] > 0 {
                continue;
            }
            let Some(z) = depth_at(depth, camera.depth_scale, u, v) else {
                continue;
            };
            let p = base_point(camera, u, v, z);
            if g.support.height_of(&p) < params.min_height || near_target(&p) {
                continue;
            }
            let key = (p.coords / params.voxel).map(|c| c.floor() as i64);
            voxels.entry((key.x, key.y, key.z)).or_insert(p);
        }
    }
    let mut balls: Vec<Point3<f64>> = voxels.into_values().collect();
    balls.sort_by(|a, b| (a - g.centroid).norm().total_cmp(&(b - g.centroid).norm()));
    balls.truncate(params.max_points);
    obstacles.extend(balls.into_iter().map(|centre| Obstacle::Sphere {
        centre,
        radius: params.radius,
    }));
    Scene {
        obstacles,
        target: Some(0),
    }
}

/// Plans the grasp of a located target from `start`: P = E + d z, the gripper
/// pointing down and turned to the located yaw, clear of [`scene_of`]'s
/// obstacles (its depth balls within 0.5 m of the arm's way: the tool's straight
/// way from its start to above the target, and the column from the base).
///
/// # Errors
/// [`crate::Error::Trajectory`]: a start of the wrong length or outside the
/// limits, an unreachable target, a collision no raise of P avoids.
pub fn plan(
    located: &Located,
    camera: &Camera,
    depth: &DepthImage,
    chain: &SerialChain,
    start: &[f64],
    options: &PlanOptions,
) -> Result<Plan> {
    let target = GraspTarget {
        position: located.base_xyz.coords,
        height: located.geometry.height,
        orientation: ToolOrientation {
            approach: -Vector3::z(),
            yaw: Some(located.geometry.yaw),
        },
    };
    let mut scene = scene_of(located, camera, depth, &ObstacleParams::default());
    // Keep the depth balls near the way the arm will go: within 0.5 m of the
    // tool's straight way from its start to above the target, or of the
    // column from the arm's base up to there.
    let tool_start = chain
        .fk(start)
        .map_err(trajectory::Error::from)?
        .translation
        .vector;
    let above = located.base_xyz.coords + Vector3::z() * (located.geometry.height + 0.3);
    let base = chain.base().translation.vector;
    let near = |c: &Point3<f64>| {
        let point = Obstacle::Sphere {
            centre: *c,
            radius: 0.0,
        };
        [(tool_start, above), (base, above)].iter().any(|(a, b)| {
            point.distance_to_segment(&Point3::from(*a), &Point3::from(*b)) < NEAR_PATH
        })
    };
    scene.obstacles.retain(|o| match o {
        Obstacle::Sphere { centre, .. } => near(centre),
        _ => true,
    });
    Ok(plan_grasp(chain, start, &target, &scene, options)?)
}

/// Depth balls farther than this from the arm's way are left out, metres.
const NEAR_PATH: f64 = 0.5;
