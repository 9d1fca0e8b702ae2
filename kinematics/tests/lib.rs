//! Kinematics: FK against the paper, Jacobians against finite differences, IK
//! round trips on every shipped model (closed form and numeric).

use kinematics::{
    Arm, EOD5_LIMITS, Error, IkMode, IkOptions, IkSolution, IkSolver, SerialChain, ToolAxis,
    eod5_ik, eod5_ik_nearest,
};
use nalgebra::{Isometry3, Vector3};
use proptest::prelude::*;

fn arms() -> Vec<Arm> {
    let text = include_str!("data/arms.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    ["puma560", "ur5", "panda", "eod5"]
        .iter()
        .map(|k| Arm::from_json(&v[k]).unwrap())
        .collect()
}

/// Uniform numbers in [0, 1) from a xorshift generator.
fn uniform_stream(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn within_limits(arm: &SerialChain, u: &[f64]) -> Vec<f64> {
    arm.joints()
        .iter()
        .zip(u)
        .map(|(j, &t)| {
            let (lo, hi) = (j.limits.0.max(-3.0), j.limits.1.min(3.0));
            lo + (hi - lo) * t
        })
        .collect()
}

#[test]
fn paper_angles_reach_the_paper_points() {
    let arm = SerialChain::eod5();
    for (deg, point) in [
        ([15.0, -43.4, 75.6, -30.0, 0.0], [1.02, 0.27, 0.12]),
        ([14.8, -49.5, 77.3, -30.0, 0.0], [1.02, 0.27, 0.22]),
    ] {
        let q = deg.map(f64::to_radians);
        let p = arm.fk(&q).unwrap().translation.vector;
        let d = (p - Vector3::from(point)).amax();
        assert!(
            d < 0.006,
            "{deg:?}: {p:?} is {d} m (largest coordinate) from {point:?}"
        );
    }
    // The json model is the same arm.
    let json = &arms()[3];
    assert!(json.chain.is_eod5());
    assert_eq!(json.mode, IkMode::PositionAndAxis(ToolAxis::Z));
}

#[test]
fn paper_points_give_the_paper_angles() {
    // P and E approached straight down; the closed form's nearest solution to
    // the paper's angles is within a few degrees of them (the model reproduces
    // the paper's points only within 6 mm).
    let down = Vector3::new(0.0, 0.0, -1.0);
    for (point, deg) in [
        ([1.02, 0.27, 0.22], [14.8, -49.5, 77.3, -30.0, 0.0]),
        ([1.02, 0.27, 0.12], [15.0, -43.4, 75.6, -30.0, 0.0]),
    ] {
        let seed = deg.map(f64::to_radians);
        let q = eod5_ik_nearest(&Vector3::from(point), &down, &seed, &EOD5_LIMITS).unwrap();
        for (a, b) in q.iter().zip(&seed) {
            assert!(
                (a - b).abs().to_degrees() < 3.5,
                "{:?} vs {deg:?}",
                q.map(f64::to_degrees)
            );
        }
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let arm = SerialChain::eod5();
    assert!(matches!(
        arm.fk(&[0.0; 4]),
        Err(Error::JointCount {
            expected: 5,
            found: 4
        })
    ));
    assert!(matches!(
        arm.fk(&[f64::NAN; 5]),
        Err(Error::NotFinite { .. })
    ));
    assert!(matches!(
        arm.check_limits(&[0.0, 1.0, 0.0, 0.0, 0.0]),
        Err(Error::JointLimit { .. })
    ));
    let far = nalgebra::Isometry3::translation(5.0, 0.0, 0.0);
    let mut opts = IkOptions::default();
    opts.restarts = 3;
    match arm.ik(&far, &[0.0; 5], IkMode::Position, &opts) {
        Err(Error::Unreachable {
            best,
            position_error,
            ..
        }) => {
            assert_eq!(best.len(), 5);
            assert!(position_error > 3.0);
        }
        other => panic!("{other:?}"),
    }
    let nan = nalgebra::Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        arm.ik(&nan, &[0.0; 5], IkMode::Position, &opts),
        Err(Error::NotFinite { .. })
    ));
    assert!(
        eod5_ik(
            &Vector3::new(5.0, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, -1.0),
            0.0,
            &EOD5_LIMITS
        )
        .is_empty()
    );
    assert!(
        eod5_ik(
            &Vector3::new(0.5, 0.0, 0.2),
            &Vector3::zeros(),
            0.0,
            &EOD5_LIMITS
        )
        .is_empty()
    );
    let bad = serde_json::json!({"joints": [{"type": "spherical"}]});
    assert!(matches!(Arm::from_json(&bad), Err(Error::Json(_))));
    let bad = serde_json::json!({"dof": 3, "joints": [{"type": "revolute"}]});
    assert!(matches!(Arm::from_json(&bad), Err(Error::Json(_))));
    let bad = serde_json::json!({"joints": [{"type": "revolute", "qlim": [1.0, -1.0]}]});
    assert!(matches!(
        Arm::from_json(&bad),
        Err(Error::InvalidModel { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobians_agree_with_finite_differences(u in prop::collection::vec(0.0f64..1.0, 7)) {
        for arm in arms() {
            let c = &arm.chain;
            let q = within_limits(c, &u[..c.dof()]);
            let j = c.jacobian(&q).unwrap();
            let t0 = c.fk(&q).unwrap();
            let h = 1e-6;
            for k in 0..c.dof() {
                let mut qp = q.clone();
                qp[k] += h;
                let t1 = c.fk(&qp).unwrap();
                let dv = (t1.translation.vector - t0.translation.vector) / h;
                let dw = (t1.rotation * t0.rotation.inverse()).scaled_axis() / h;
                for r in 0..3 {
                    prop_assert!((j[(r, k)] - dv[r]).abs() < 1e-5, "{} lin {r},{k}", c.name());
                    prop_assert!((j[(r + 3, k)] - dw[r]).abs() < 1e-5, "{} ang {r},{k}", c.name());
                }
            }
        }
    }

    #[test]
    fn eod5_closed_form_round_trip(u in prop::collection::vec(0.0f64..1.0, 5)) {
        let arm = SerialChain::eod5();
        let q: Vec<f64> = EOD5_LIMITS.iter().zip(&u).map(|(l, t)| l.0 + (l.1 - l.0) * t).collect();
        let t = arm.fk(&q).unwrap();
        let p = t.translation.vector;
        let a = t.rotation * Vector3::z();
        let sols = eod5_ik(&p, &a, q[4], &EOD5_LIMITS);
        prop_assert!(sols.iter().any(|s| s.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-9)), "{q:?} not in {sols:?}");
        for s in &sols {
            let ts = arm.fk(s).unwrap();
            prop_assert!((ts.translation.vector - p).norm() < 1e-9);
            prop_assert!((ts.rotation * Vector3::z() - a).norm() < 1e-9);
            prop_assert!(arm.check_limits(s).is_ok());
        }
    }
}

/// The numeric solver meets the issue's bar on fixed pseudo-random targets
/// (a deterministic set, so the result is the same every run): on every arm at
/// least 99.5 % of 400 round trips succeed, each success reproduces the pose
/// within the tolerance and the limits, and each failure is a typed
/// `Unreachable` carrying its residual. (As a proptest this was flaky: the
/// solver's 99.9 % on Panda makes a failure among 256 random cases likely.)
#[test]
fn numeric_ik_round_trip() {
    for arm in arms() {
        let opts = IkOptions::default().with_tolerance(1e-9, 1e-9);
        round_trips(&arm, |t, seed| arm.chain.ik(t, seed, arm.mode, &opts));
    }
}

/// The same round trips through an [`IkSolver`] and its table of warm starts.
#[test]
fn ik_solver_round_trip() {
    for arm in arms() {
        let solver = IkSolver::new(arm.chain.clone(), arm.mode, 256, 3).unwrap();
        let opts = IkOptions::default().with_tolerance(1e-9, 1e-9);
        round_trips(&arm, |t, seed| solver.solve(t, seed, &opts));
    }
}

/// 400 random reachable targets of `arm` from random seeds: at least 99.5 %
/// solved, each success reproducing the pose within 1e-9 and the limits, each
/// failure a typed `Unreachable`.
fn round_trips(
    arm: &Arm,
    solve: impl Fn(&Isometry3<f64>, &[f64]) -> kinematics::Result<IkSolution>,
) {
    let mut uniform = uniform_stream(0x2545_F491_4F6C_DD1D);
    let c = &arm.chain;
    let (mut ok, n) = (0, 400);
    for _ in 0..n {
        let u: Vec<f64> = (0..c.dof()).map(|_| 0.02 + 0.96 * uniform()).collect();
        let s: Vec<f64> = (0..c.dof()).map(|_| uniform()).collect();
        let (q, seed) = (within_limits(c, &u), within_limits(c, &s));
        let target = c.fk(&q).unwrap();
        match solve(&target, &seed) {
            Ok(sol) => {
                let got = c.fk(&sol.q).unwrap();
                assert!(
                    (got.translation.vector - target.translation.vector).norm() <= 1e-9,
                    "{}",
                    c.name()
                );
                assert!(c.check_limits(&sol.q).is_ok());
                let ori = match arm.mode {
                    IkMode::Pose => {
                        let r = got.rotation.to_rotation_matrix().inverse()
                            * target.rotation.to_rotation_matrix();
                        kinematics::log_rotation(r.matrix()).norm()
                    }
                    _ => (got.rotation * Vector3::z() - target.rotation * Vector3::z()).norm(),
                };
                assert!(ori <= 1e-8, "{}: {ori}", c.name());
                ok += 1;
            }
            Err(Error::Unreachable { position_error, .. }) => assert!(position_error.is_finite()),
            Err(e) => panic!("{}: {e}", c.name()),
        }
    }
    assert!(ok * 1000 >= n * 995, "{}: {ok} of {n}", c.name());
}

/// A seed that already solves the target is tried first: the solver returns it
/// untouched; an empty table is refused; the same inputs give the same answer.
#[test]
fn ik_solver_tries_a_close_seed_first() {
    for arm in arms() {
        let c = &arm.chain;
        assert!(matches!(
            IkSolver::new(c.clone(), arm.mode, 0, 0),
            Err(Error::InvalidModel { .. })
        ));
        let solver = IkSolver::new(c.clone(), arm.mode, 64, 1).unwrap();
        let q = within_limits(c, &vec![0.37; c.dof()]);
        let target = c.fk(&q).unwrap();
        let sol = solver.solve(&target, &q, &IkOptions::default()).unwrap();
        assert_eq!((sol.restarts, sol.iterations), (0, 0), "{}", c.name());
        assert_eq!(sol.q, q);
        let far = within_limits(c, &vec![0.9; c.dof()]);
        let (a, b) = (
            solver.solve(&target, &far, &IkOptions::default()).unwrap(),
            solver.solve(&target, &far, &IkOptions::default()).unwrap(),
        );
        assert_eq!(a, b);
    }
}

#[test]
fn fk_all_gives_every_link_then_the_tool() {
    for arm in arms() {
        let c = &arm.chain;
        let q: Vec<f64> = (0..c.dof()).map(|i| 0.1 * (i as f64 + 1.0)).collect();
        let frames = c.fk_all(&q).unwrap();
        assert_eq!(frames.len(), c.dof() + 1);
        let tool = c.fk(&q).unwrap();
        assert!((frames[c.dof()].translation.vector - tool.translation.vector).norm() < 1e-12);
        // No tool transform in these models: the last link is the tool frame.
        assert!((frames[c.dof() - 1].translation.vector - tool.translation.vector).norm() < 1e-12);
    }
    // eod5's first link ends on the waist axis, d1 = 0.40 m up.
    let f = SerialChain::eod5()
        .fk_all(&[0.3, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert!((f[0].translation.vector - Vector3::new(0.0, 0.0, 0.4)).norm() < 1e-12);
}

#[test]
fn a_huge_wrist_value_does_not_hang_the_closed_form() {
    // Found by reading fit_limits for the hostile-input issue: stepping by 2 pi
    // from 1e300 never reaches the limits.
    let p = kinematics::nalgebra::Vector3::new(1.02, 0.27, 0.12);
    let a = kinematics::nalgebra::Vector3::new(0.0, 0.0, -1.0);
    let sols = kinematics::eod5_ik(&p, &a, 1e300, &kinematics::EOD5_LIMITS);
    assert!(sols.iter().all(|q| q.iter().all(|v| v.is_finite())));
    let wrapped = kinematics::eod5_ik(&p, &a, 7.0, &kinematics::EOD5_LIMITS);
    assert!(
        !wrapped.is_empty()
            && wrapped
                .iter()
                .all(|q| (q[4] - (7.0 - std::f64::consts::TAU)).abs() < 1e-12)
    );
}

#[test]
fn urdf_chains_match_the_arm_json_models() {
    let files = [
        include_str!("data/urdf/puma560.urdf"),
        include_str!("data/urdf/ur5.urdf"),
        include_str!("data/urdf/panda.urdf"),
        include_str!("data/urdf/eod5.urdf"),
    ];
    for (arm, text) in arms().iter().zip(files) {
        let u = SerialChain::from_urdf(text, None, None).unwrap();
        assert_eq!(u.dof(), arm.chain.dof(), "{}", arm.chain.name());
        for (a, b) in u.joints().iter().zip(arm.chain.joints()) {
            assert_eq!(a.limits, b.limits, "{}", a.name);
        }
        let mut x = 0.37f64;
        for _ in 0..50 {
            let t: Vec<f64> = (0..u.dof())
                .map(|_| {
                    x = (x * 997.0 + 0.123).fract();
                    x
                })
                .collect();
            let q = within_limits(&arm.chain, &t);
            let (fa, fb) = (u.fk(&q).unwrap(), arm.chain.fk(&q).unwrap());
            assert!(
                (fa.translation.vector - fb.translation.vector).norm() < 1e-12,
                "{}",
                arm.chain.name()
            );
            assert!(fa.rotation.angle_to(&fb.rotation) < 1e-12);
        }
    }
}

#[test]
fn bad_urdf_is_an_invalid_model() {
    let two_leaves = r#"<robot name="y"><link name="b"/><link name="l"/><link name="r"/>
        <joint name="a" type="revolute"><parent link="b"/><child link="l"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="c" type="revolute"><parent link="b"/><child link="r"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let floating = r#"<robot name="f"><link name="b"/><link name="l"/>
        <joint name="a" type="floating"><parent link="b"/><child link="l"/></joint></robot>"#;
    let only_fixed = r#"<robot name="x"><link name="b"/><link name="l"/>
        <joint name="a" type="fixed"><parent link="b"/><child link="l"/></joint></robot>"#;
    for (text, tip, needle) in [
        ("<robot", None, "URDF"),
        (two_leaves, None, "several leaf links"),
        (two_leaves, Some("nope"), "no link"),
        (floating, None, "not supported"),
        (only_fixed, None, "no movable joint"),
    ] {
        let e = SerialChain::from_urdf(text, None, tip).unwrap_err();
        assert!(
            matches!(e, Error::InvalidModel { .. }) && e.to_string().contains(needle),
            "{e}"
        );
    }
    // Naming the tip picks one branch of the tree.
    assert_eq!(
        SerialChain::from_urdf(two_leaves, None, Some("r"))
            .unwrap()
            .joints()[0]
            .name,
        "c"
    );
}

/// Targets reached with several joints exactly at a limit (the corners of the
/// joint box, where clamping matters most): the numeric IK still finds a
/// configuration within the limits for nearly all of them.
#[test]
fn corner_targets_at_several_joint_limits() {
    let mut uniform = uniform_stream(0x9E37_79B9_7F4A_7C15);
    for arm in arms() {
        let c = &arm.chain;
        let solver = IkSolver::new(c.clone(), arm.mode, 256, 5).unwrap();
        let opts = IkOptions::default().with_tolerance(1e-9, 1e-9);
        let (mut ok, mut ok_plain, n) = (0, 0, 200);
        for _ in 0..n {
            // Each joint at its lower or upper limit with probability 1/3 each.
            let u: Vec<f64> = (0..c.dof())
                .map(|_| match (uniform() * 3.0) as u32 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => uniform(),
                })
                .collect();
            let q = within_limits(c, &u);
            let seed = within_limits(c, &(0..c.dof()).map(|_| uniform()).collect::<Vec<_>>());
            let target = c.fk(&q).unwrap();
            for (solved, count) in [
                (solver.solve(&target, &seed, &opts), &mut ok),
                (c.ik(&target, &seed, arm.mode, &opts), &mut ok_plain),
            ] {
                match solved {
                    Ok(sol) => {
                        assert!(c.check_limits(&sol.q).is_ok(), "{}", c.name());
                        let got = c.fk(&sol.q).unwrap();
                        assert!(
                            (got.translation.vector - target.translation.vector).norm() <= 1e-9
                        );
                        *count += 1;
                    }
                    Err(Error::Unreachable { .. }) => {}
                    Err(e) => panic!("{}: {e}", c.name()),
                }
            }
        }
        assert!(
            ok * 100 >= n * 98 && ok_plain * 100 >= n * 98,
            "{}: {ok}, {ok_plain} of {n}",
            c.name()
        );
    }
}
