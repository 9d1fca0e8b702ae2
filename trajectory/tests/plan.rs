//! Whole grasp plans.

use kinematics::SerialChain;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use trajectory::{
    Adjustment, Error, GraspTarget, Limits, Obstacle, PlanOptions, Scene, SegmentKind,
    ToolOrientation, plan_grasp,
};

use crate::common::{paper_start, paper_target, tool};

fn paper_options() -> PlanOptions {
    let mut o = PlanOptions::default();
    o.approach_period = Some(5.0);
    o
}

/// The target's box and the table under it, as the vision side reports them.
fn paper_scene() -> Scene {
    let e = paper_target().position;
    Scene {
        obstacles: vec![
            Obstacle::Box {
                centre: Point3::from(e),
                half_extents: Vector3::new(0.03, 0.03, 0.05),
                yaw: 0.0,
            },
            Obstacle::HalfSpace {
                point: Point3::new(0.0, 0.0, e.z - 0.05),
                normal: Vector3::z(),
            },
        ],
        target: Some(0),
    }
}

#[test]
fn the_papers_case() {
    let arm = SerialChain::eod5();
    let target = paper_target();
    let plan = plan_grasp(
        &arm,
        &paper_start(),
        &target,
        &paper_scene(),
        &paper_options(),
    )
    .unwrap();
    assert!(plan.adjustments.is_empty(), "{:?}", plan.adjustments);
    let kinds: Vec<_> = plan.segments().iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [
            SegmentKind::Approach,
            SegmentKind::Pause,
            SegmentKind::Descend,
            SegmentKind::Close,
            SegmentKind::Lift
        ]
    );
    let seg = |k| {
        plan.segments()
            .iter()
            .find(|s| s.kind == k)
            .unwrap()
            .clone()
    };
    let approach = seg(SegmentKind::Approach);
    assert!((approach.t1 - 5.0).abs() < 1e-12);
    // Reaches P = E + d z with zero velocity; E at the end of the descent.
    let at_p = plan.state_at(approach.t1);
    let p = target.position + Vector3::z() * target.height;
    assert!((tool(&arm, &at_p.q) - p).norm() < 1e-9);
    assert!(at_p.qd.iter().all(|v| v.abs() < 1e-12));
    let at_e = plan.state_at(seg(SegmentKind::Descend).t1);
    assert!((tool(&arm, &at_e.q) - target.position).norm() < 1e-9);
    // The joints at P are those the peers' closed form gives (notes C6, degrees).
    let want = [14.826, -48.481, 75.379, -26.898, 0.0];
    for (q, w) in plan.q_pre_grasp.iter().zip(want) {
        assert!((q.to_degrees() - w).abs() < 1e-3, "{:?}", plan.q_pre_grasp);
    }
    // Within 0.1 mm of the line between samples too, at 100 Hz and at 1 kHz.
    let limits = Limits::for_chain(&arm, 0.5, 1.0);
    for dt in [0.01, 0.001] {
        let v = plan.validate(&arm, &limits, dt, 1e-4).unwrap();
        assert!(
            v.line_deviation < 1e-4 && v.join_position_jump < 1e-12 && v.join_velocity_jump < 1e-12,
            "{v:?}"
        );
    }
    // Velocities continuous everywhere: no step bigger than a_max dt between samples.
    let s = plan.sample(0.001).unwrap();
    for i in 1..s.len() {
        let dt = s.t[i] - s.t[i - 1];
        for j in 0..5 {
            assert!(
                (s.qd(i)[j] - s.qd(i - 1)[j]).abs() <= 1.0 * dt + 1e-12,
                "joint {j} at {}",
                s.t[i]
            );
        }
    }
    // Back at P at rest at the end.
    let end = plan.state_at(plan.duration());
    assert!((tool(&arm, &end.q) - p).norm() < 1e-9 && end.qd.iter().all(|v| v.abs() < 1e-12));
}

#[test]
fn a_too_short_period_names_the_joint() {
    let arm = SerialChain::eod5();
    let mut o = paper_options();
    o.approach_period = Some(0.5);
    let e = plan_grasp(&arm, &paper_start(), &paper_target(), &Scene::default(), &o).unwrap_err();
    assert!(
        matches!(e, Error::LimitExceeded { quantity, .. } if quantity == "velocity" || quantity == "acceleration"),
        "{e}"
    );
    let named = arm
        .joints()
        .iter()
        .any(|j| e.to_string().contains(&format!("joint {} ", j.name)));
    assert!(named, "{e}");
}

#[test]
fn an_obstacle_on_the_approach_raises_the_pre_grasp_point() {
    let arm = SerialChain::eod5();
    let mut scene = paper_scene();
    // A ball just under where the tool passes midway through the approach: lifting P
    // lifts that part of the path.
    let e = paper_target().position;
    let free = plan_grasp(
        &arm,
        &paper_start(),
        &paper_target(),
        &scene,
        &paper_options(),
    )
    .unwrap();
    let passing = tool(&arm, &free.state_at(0.5 * 5.0).q);
    scene.obstacles.push(Obstacle::Sphere {
        centre: Point3::from(passing - Vector3::z() * 0.06),
        radius: 0.02,
    });
    let plan = plan_grasp(
        &arm,
        &paper_start(),
        &paper_target(),
        &scene,
        &paper_options(),
    )
    .unwrap();
    let Some(Adjustment::RaisedPreGrasp { by, contact }) = plan.adjustments.last().cloned() else {
        panic!("no adjustment");
    };
    assert!(by > 0.0 && contact.obstacle == 2, "{:?}", plan.adjustments);
    assert!((plan.pre_grasp.z - (e.z + 0.10 + by)).abs() < 1e-12);
    let v = plan
        .validate(&arm, &Limits::for_chain(&arm, 0.5, 1.0), 0.01, 1e-4)
        .unwrap();
    assert!(v.line_deviation < 1e-4);
}

#[test]
fn a_table_above_the_grasp_is_a_collision() {
    let arm = SerialChain::eod5();
    let scene = Scene {
        obstacles: vec![Obstacle::HalfSpace {
            point: Point3::new(0.0, 0.0, 0.2),
            normal: Vector3::z(),
        }],
        target: None,
    };
    let e = plan_grasp(
        &arm,
        &paper_start(),
        &paper_target(),
        &scene,
        &paper_options(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Collision { obstacle: 0, .. }), "{e}");
}

#[test]
fn bad_plans_are_typed_errors() {
    let arm = SerialChain::eod5();
    let start = paper_start();
    let t = paper_target();
    let o = paper_options();
    let s = Scene::default();
    let mut far = t.clone();
    far.position = Vector3::new(3.0, 0.0, 0.1);
    assert!(matches!(
        plan_grasp(&arm, &start, &far, &s, &o),
        Err(Error::Unreachable { .. })
    ));
    let mut nan = t.clone();
    nan.position.y = f64::NAN;
    assert!(matches!(
        plan_grasp(&arm, &start, &nan, &s, &o),
        Err(Error::InvalidInput(_))
    ));
    let mut flat = t.clone();
    flat.height = 0.0;
    assert!(matches!(
        plan_grasp(&arm, &start, &flat, &s, &o),
        Err(Error::InvalidInput(_))
    ));
    assert!(matches!(
        plan_grasp(&arm, &start[..4], &t, &s, &o),
        Err(Error::Kinematics(_))
    ));
    let mut outside = start.clone();
    outside[1] = 1.0; // big arm beyond +30 deg
    assert!(matches!(
        plan_grasp(&arm, &outside, &t, &s, &o),
        Err(Error::Kinematics(_))
    ));
    let bad_scene = Scene {
        obstacles: vec![],
        target: Some(3),
    };
    assert!(matches!(
        plan_grasp(&arm, &start, &t, &bad_scene, &o),
        Err(Error::InvalidInput(_))
    ));
    // Sampling that would exhaust memory is refused.
    let plan = plan_grasp(&arm, &start, &t, &s, &o).unwrap();
    assert!(matches!(plan.sample(1e-9), Err(Error::InvalidInput(_))));
    assert!(matches!(plan.sample(0.0), Err(Error::InvalidInput(_))));
    let mut many = o.clone();
    many.points = trajectory::MAX_LINE_POINTS + 1;
    assert!(matches!(
        plan_grasp(&arm, &start, &t, &s, &many),
        Err(Error::InvalidInput(_))
    ));
    let mut tiny = o.clone();
    tiny.raise_step = 1e-300; // would re-plan 3e299 times
    assert!(matches!(
        plan_grasp(&arm, &start, &t, &s, &tiny),
        Err(Error::InvalidInput(_))
    ));
    let mut bad_o = o.clone();
    bad_o.pause = -1.0;
    assert!(matches!(
        plan_grasp(&arm, &start, &t, &s, &bad_o),
        Err(Error::InvalidInput(_))
    ));
}

#[test]
fn the_yaw_turns_the_wrist() {
    let arm = SerialChain::eod5();
    for yaw in [0.0, 0.7, -1.2, 2.5] {
        let mut t = paper_target();
        t.orientation = ToolOrientation {
            approach: -Vector3::z(),
            yaw: Some(yaw),
        };
        let plan = plan_grasp(
            &arm,
            &paper_start(),
            &t,
            &Scene::default(),
            &paper_options(),
        )
        .unwrap();
        let x = arm.fk(&plan.q_grasp).unwrap().rotation * Vector3::x();
        // The jaw axis is along (cos yaw, sin yaw, 0), either way round.
        let cross = x.x * yaw.sin() - x.y * yaw.cos();
        assert!(
            cross.abs() < 1e-9 && x.z.abs() < 1e-9,
            "yaw {yaw}: x = {x:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_reachable_targets_plan_validly_or_fail_typed(
        r in 0.5..1.4f64, az in -2.8..2.8f64, z in -0.2..0.6f64, d in 0.02..0.3f64,
    ) {
        let arm = SerialChain::eod5();
        let target = GraspTarget {
            position: Vector3::new(r * az.cos(), r * az.sin(), z),
            height: d,
            orientation: ToolOrientation::default(),
        };
        match plan_grasp(&arm, &paper_start(), &target, &Scene::default(), &PlanOptions::default()) {
            Ok(plan) => {
                let v = plan.validate(&arm, &Limits::for_chain(&arm, 0.5, 1.0), 0.005, 1e-4).unwrap();
                prop_assert!(v.velocity_ratio <= 1.0 + 1e-9 && v.acceleration_ratio <= 1.0 + 1e-9);
                prop_assert!(v.join_position_jump < 1e-12 && v.join_velocity_jump < 1e-12);
                prop_assert!((tool(&arm, &plan.q_grasp) - target.position).norm() < 1e-9);
            }
            Err(e) => prop_assert!(
                matches!(e, Error::Unreachable { .. } | Error::BranchSwitch { .. } | Error::OffLine { .. }),
                "{e}"
            ),
        }
    }
}

#[test]
fn numeric_arms_plan_valid_grasps() {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../../kinematics/tests/data/arms.json")).unwrap();
    let cases = [
        (
            "ur5",
            vec![0.0, -1.2, 1.2, -1.57, -1.57, 0.0],
            Vector3::new(0.4, 0.2, 0.1),
        ),
        (
            "panda",
            vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8],
            Vector3::new(0.5, 0.1, 0.2),
        ),
    ];
    for (name, start, e) in cases {
        let arm = kinematics::Arm::from_json(&v[name]).unwrap().chain;
        let target = GraspTarget {
            position: e,
            height: 0.1,
            orientation: ToolOrientation::default(),
        };
        let plan = plan_grasp(
            &arm,
            &start,
            &target,
            &Scene::default(),
            &PlanOptions::default(),
        )
        .unwrap();
        let v = plan
            .validate(&arm, &Limits::for_chain(&arm, 0.5, 1.0), 0.005, 1e-4)
            .unwrap();
        assert!(
            v.line_deviation < 1e-4 && v.velocity_ratio <= 1.0 + 1e-9,
            "{name}: {v:?}"
        );
        assert!((tool(&arm, &plan.q_grasp) - e).norm() < 1e-6, "{name}");
        let down = arm.fk(&plan.q_grasp).unwrap().rotation * Vector3::z();
        assert!(
            (down + Vector3::z()).norm() < 1e-6,
            "{name}: tool axis {down:?}"
        );
    }
}
