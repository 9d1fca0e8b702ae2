//! Cartesian lines.

use kinematics::SerialChain;
use nalgebra::Vector3;
use trajectory::{Error, Limits, LineRequest, LineSegment, ToolOrientation};

use crate::common::tool;

fn request(from: Vector3<f64>, to: Vector3<f64>, points: usize) -> LineRequest {
    LineRequest {
        from,
        to,
        orientation: ToolOrientation::default(),
        points,
        tolerance: 1e-4,
        period: None,
        tool_speed: 0.1,
        tool_acceleration: 0.25,
    }
}

fn limits(arm: &SerialChain) -> Limits {
    Limits::for_chain(arm, 0.5, 1.0)
}

#[test]
fn the_paper_descent_stays_on_the_line() {
    let arm = SerialChain::eod5();
    let (p, e) = (
        Vector3::new(1.02, 0.27, 0.22),
        Vector3::new(1.02, 0.27, 0.12),
    );
    let seed = [0.26, -0.85, 1.32, -0.47, 0.0];
    for n in [5, 20, 100] {
        let line =
            LineSegment::plan(&arm, &request(p, e, n), &seed, &limits(&arm), "descend").unwrap();
        let dev = line.max_deviation(&arm, 16).unwrap();
        assert!(dev < 1e-4, "N = {n}: {dev}");
        let (b, f) = (line.state_at(0.0), line.state_at(line.period()));
        assert!((tool(&arm, &b.q) - p).norm() < 1e-9 && (tool(&arm, &f.q) - e).norm() < 1e-9);
        assert!(
            b.qd.iter()
                .chain(&f.qd)
                .chain(&b.qdd)
                .chain(&f.qdd)
                .all(|v| v.abs() < 1e-12)
        );
        // The tool axis stays vertical.
        let z = arm
            .fk(&line.state_at(0.5 * line.period()).q)
            .unwrap()
            .rotation
            * Vector3::z();
        assert!((z + Vector3::z()).norm() < 1e-6, "{z:?}");
    }
    // The deviation falls with more points.
    let dev = |n| {
        LineSegment::plan(&arm, &request(p, e, n), &seed, &limits(&arm), "descend")
            .unwrap()
            .max_deviation(&arm, 16)
            .unwrap()
    };
    assert!(dev(40) < dev(5));
}

#[test]
fn the_tool_speed_profile_is_smooth_and_limited() {
    let arm = SerialChain::eod5();
    let (p, e) = (
        Vector3::new(1.02, 0.27, 0.22),
        Vector3::new(1.02, 0.27, 0.12),
    );
    let line = LineSegment::plan(
        &arm,
        &request(p, e, 20),
        &[0.26, -0.85, 1.32, -0.47, 0.0],
        &limits(&arm),
        "descend",
    )
    .unwrap();
    let t = line.period();
    // 0.1 m at <= 0.1 m/s with a quintic time law: T >= 1.875 s.
    assert!(t >= 1.875 - 1e-9, "{t}");
    let h = 1e-4;
    let mut peak = 0.0f64;
    for i in 1..100 {
        let ti = t * f64::from(i) / 100.0;
        let v = (tool(&arm, &line.state_at(ti + h).q) - tool(&arm, &line.state_at(ti - h).q))
            .norm()
            / (2.0 * h);
        peak = peak.max(v);
    }
    assert!(peak <= 0.1 * (1.0 + 1e-3) && peak > 0.09, "{peak}");
}

#[test]
fn an_unreachable_point_is_named() {
    let arm = SerialChain::eod5();
    // From inside the workspace to 3 m away: the reach ends on the way.
    let req = request(Vector3::new(1.0, 0.0, 0.3), Vector3::new(3.0, 0.0, 0.3), 21);
    let e = LineSegment::plan(
        &arm,
        &req,
        &[0.0, -0.8, 1.3, -0.5, 0.0],
        &limits(&arm),
        "descend",
    )
    .unwrap_err();
    match e {
        Error::Unreachable {
            index, position, ..
        } => {
            assert!(index > 0 && index < 21, "{index}");
            assert!((position.x - (1.0 + 0.1 * index as f64)).abs() < 1e-12);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn a_branch_switch_is_refused() {
    let arm = SerialChain::eod5();
    // Behind the waist's +-170 deg limit the arm can only follow the line by
    // turning round (q1 jumps by about pi, reaching over its back).
    let r = 0.9;
    let at = |deg: f64| Vector3::new(r * deg.to_radians().cos(), r * deg.to_radians().sin(), 0.3);
    let mut req = request(at(160.0), at(200.0), 9);
    req.tolerance = 1.0; // the chord is what is tested here, not the deviation
    let seed = kinematics::eod5_ik_nearest(
        &at(160.0),
        &-Vector3::z(),
        &[2.8, -0.8, 1.3, -0.5, 0.0],
        &kinematics::EOD5_LIMITS,
    )
    .unwrap();
    let e = LineSegment::plan(&arm, &req, &seed, &limits(&arm), "descend").unwrap_err();
    assert!(
        matches!(e, Error::BranchSwitch { jump, .. } if jump > 1.0)
            || matches!(e, Error::Unreachable { index, .. } if index > 0),
        "{e}"
    );
}

#[test]
fn bad_requests_are_errors() {
    let arm = SerialChain::eod5();
    let seed = [0.26, -0.85, 1.32, -0.47, 0.0];
    let good = request(
        Vector3::new(1.02, 0.27, 0.22),
        Vector3::new(1.02, 0.27, 0.12),
        20,
    );
    let mut cases = Vec::new();
    let mut r = good.clone();
    r.points = 1;
    cases.push(r);
    let mut r = good.clone();
    r.to.x = f64::NAN;
    cases.push(r);
    let mut r = good.clone();
    r.orientation.approach = Vector3::zeros();
    cases.push(r);
    let mut r = good.clone();
    r.period = Some(-1.0);
    cases.push(r);
    let mut r = good.clone();
    r.tool_speed = 0.0;
    cases.push(r);
    for r in cases {
        let e = LineSegment::plan(&arm, &r, &seed, &limits(&arm), "descend").unwrap_err();
        assert!(matches!(e, Error::InvalidInput(_)), "{e}");
    }
    // Too few points: the chord bows off the line by ~1 mm (> 0.1 mm).
    let mut r = good;
    r.points = 2;
    let e = LineSegment::plan(&arm, &r, &seed, &limits(&arm), "descend").unwrap_err();
    assert!(
        matches!(e, Error::OffLine { deviation, .. } if deviation > 1e-4),
        "{e}"
    );
}
