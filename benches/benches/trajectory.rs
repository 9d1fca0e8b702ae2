//! Trajectory: the synchronised rest-to-rest segment (what Ruckig's
//! `calculate` is compared with), and planning the paper's whole grasp motion.

use std::hint::black_box;

use boxgrasp_benches::XorShift;
use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::SerialChain;
use kinematics::nalgebra::{Point3, Vector3};
use trajectory::{
    GraspTarget, JointSegment, Limits, Obstacle, PlanOptions, Profile, Scene, ToolOrientation,
    plan_grasp,
};

fn paper_start() -> Vec<f64> {
    [0.0f64, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

fn traj(c: &mut Criterion) {
    let arm = SerialChain::eod5();
    let limits = Limits::for_chain(&arm, 0.5, 1.0);
    let s = paper_start();
    // P's joints (the peers' closed form), and random rest-to-rest problems
    // around S -> P as in bench_traj.py (+-0.3 rad on every joint).
    let p = [0.258_771, -0.846_161, 1.315_618, -0.469_457, 0.0];
    let mut rng = XorShift::new(7);
    let mut u = || ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6;
    let problems: Vec<(Vec<f64>, Vec<f64>)> = (0..1024)
        .map(|_| {
            (
                s.iter().map(|v| v + u()).collect(),
                p.iter().map(|v| v + u()).collect(),
            )
        })
        .collect();
    let mut g = c.benchmark_group("trajectory");
    for (name, profile) in [("cubic", Profile::Cubic), ("quintic", Profile::Quintic)] {
        let mut k = 0;
        g.bench_function(format!("synchronised_{name}_5dof"), |b| {
            b.iter(|| {
                let (q0, q1) = &problems[k % problems.len()];
                k += 1;
                black_box(JointSegment::synchronised(q0, q1, profile, &limits).expect("segment"))
            });
        });
    }
    let target = GraspTarget {
        position: Vector3::new(1.02, 0.27, 0.12),
        height: 0.10,
        orientation: ToolOrientation::default(),
    };
    let mut options = PlanOptions::default();
    options.approach_period = Some(5.0);
    g.bench_function("plan_grasp_paper_no_obstacles", |b| {
        b.iter(|| {
            black_box(plan_grasp(&arm, &s, &target, &Scene::default(), &options).expect("plan"))
        });
    });
    let scene = Scene {
        obstacles: vec![
            Obstacle::Box {
                centre: Point3::from(target.position),
                half_extents: Vector3::new(0.03, 0.03, 0.05),
                yaw: 0.0,
            },
            Obstacle::HalfSpace {
                point: Point3::new(0.0, 0.0, 0.07),
                normal: Vector3::z(),
            },
        ],
        target: Some(0),
    };
    g.bench_function("plan_grasp_paper_box_and_table", |b| {
        b.iter(|| black_box(plan_grasp(&arm, &s, &target, &scene, &options).expect("plan")));
    });
    let plan = plan_grasp(&arm, &s, &target, &scene, &options).expect("plan");
    g.bench_function("sample_plan_10ms", |b| {
        b.iter(|| black_box(plan.sample(0.01).expect("samples")));
    });
    g.finish();
}

criterion_group!(benches, traj);
criterion_main!(benches);
