//! The whole chain on the demo scene (640x480): locate (filter, GrabCut on the
//! box's region, threshold and moments, the 3-D estimate), the scene's
//! obstacles, the plan; each stage alone and all together.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use grasp::grabcut::{Depth, GrabCutParams, Init, Rect, bilateral_filter, grabcut};
use grasp::kinematics::SerialChain;
use grasp::render::demo_scene;
use grasp::trajectory::PlanOptions;
use grasp::{LocateParams, ObstacleParams, locate, plan, scene_of};

fn chain(c: &mut Criterion) {
    let spec = demo_scene();
    let frame = spec.render().unwrap();
    let cam = &spec.camera;
    let (x, y, w, h) = frame.target_box.expect("visible");
    let rect = Rect::new(x - 8, y - 8, w + 16, h + 16);
    let params = LocateParams::default();
    let start: Vec<f64> = [0.0f64, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let arm = SerialChain::eod5();
    let mut options = PlanOptions::default();
    options.approach_period = Some(5.0);
    let found = locate(&frame.color, &frame.depth, cam, rect, &params).expect("located");
    // The region GrabCut sees (as locate crops it: the box grown by its size).
    let roi = Rect::new(
        rect.x - rect.width.max(32),
        rect.y - rect.height.max(32),
        3 * rect.width.max(32),
        3 * rect.height.max(32),
    );
    let crop = grasp::image::imageops::crop_imm(&frame.color, roi.x, roi.y, roi.width, roi.height)
        .to_image();
    let crop_d =
        grasp::image::imageops::crop_imm(&frame.depth, roi.x, roi.y, roi.width, roi.height)
            .to_image();
    let inner = Rect::new(rect.x - roi.x, rect.y - roi.y, rect.width, rect.height);
    // The ring searched for the support, as locate takes it: the box grown by half.
    let (gx, gy) = ((rect.width / 2).max(20), (rect.height / 2).max(20));
    let ring = (
        rect.x - gx,
        rect.y - gy,
        rect.x + rect.width + gx,
        rect.y + rect.height + gy,
    );
    let mut g = c.benchmark_group("grasp");
    g.sample_size(20);
    g.bench_function("render_demo_640x480", |b| {
        b.iter(|| black_box(spec.render()))
    });
    g.bench_function("stage_bilateral_roi", |b| {
        b.iter(|| black_box(bilateral_filter(&crop, 5, 25.0, 5.0).expect("filter")));
    });
    let gc = GrabCutParams::default().with_max_iterations(5);
    g.bench_function("stage_grabcut_rgbd_roi", |b| {
        b.iter(|| {
            let d = Depth {
                image: &crop_d,
                scale: 0.001,
            };
            black_box(grabcut(&crop, Some(d), Init::Rect(inner), &gc).expect("segmented"))
        });
    });
    g.bench_function("stage_threshold_moments", |b| {
        b.iter(|| {
            let grey = grasp::binarize::to_gray(&found.filtered);
            let lvl =
                grasp::binarize::iterative_level(&grasp::binarize::Histogram::from_image(&grey))
                    .expect("level");
            let bin = grasp::binarize::threshold(&grey, lvl.level);
            black_box(grasp::binarize::Moments::from_mask(&bin).centroid())
        });
    });
    g.bench_function("stage_geometry", |b| {
        b.iter(|| {
            black_box(
                grasp::geometry::estimate(
                    cam,
                    &frame.depth,
                    &found.segmentation,
                    ring,
                    &params.geometry,
                )
                .expect("geometry"),
            )
        });
    });
    g.bench_function("stage_scene_obstacles", |b| {
        b.iter(|| {
            black_box(scene_of(
                &found,
                cam,
                &frame.depth,
                &ObstacleParams::default(),
            ))
        });
    });
    g.bench_function("stage_plan", |b| {
        b.iter(|| {
            black_box(plan(&found, cam, &frame.depth, &arm, &start, &options).expect("plan"))
        });
    });
    g.bench_function("locate", |b| {
        b.iter(|| {
            black_box(locate(&frame.color, &frame.depth, cam, rect, &params).expect("located"))
        });
    });
    g.bench_function("images_to_plan", |b| {
        b.iter(|| {
            let f = locate(&frame.color, &frame.depth, cam, rect, &params).expect("located");
            black_box(plan(&f, cam, &frame.depth, &arm, &start, &options).expect("plan"))
        });
    });
    g.finish();
}

criterion_group!(benches, chain);
criterion_main!(benches);
