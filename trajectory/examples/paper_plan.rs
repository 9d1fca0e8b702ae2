//! The paper's case (Sec. IV.B): eod5 from the start pose (0, -83.4, 110.6, -30, 0)
//! degrees to E = (1.02, 0.27, 0.12) m with d = 0.10 m, a 5 s cubic approach.
//! Prints the plan's segments, its joints at P and E, and what validation measured.

use kinematics::SerialChain;
use nalgebra::Vector3;
use trajectory::{GraspTarget, PlanOptions, Scene, ToolOrientation, plan_grasp};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arm = SerialChain::eod5();
    let start: Vec<f64> = [0.0, -83.4, 110.6, -30.0, 0.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let target = GraspTarget {
        position: Vector3::new(1.02, 0.27, 0.12),
        height: 0.10,
        orientation: ToolOrientation::default(),
    };
    let mut options = PlanOptions::default();
    options.approach_period = Some(5.0);
    let plan = plan_grasp(&arm, &start, &target, &Scene::default(), &options)?;
    for s in plan.segments() {
        println!("{:>8}: {:6.3} .. {:6.3} s", s.kind.name(), s.t0, s.t1);
    }
    let deg = |q: &[f64]| {
        q.iter()
            .map(|v| format!("{:.3}", v.to_degrees()))
            .collect::<Vec<_>>()
    };
    println!("q at P (deg): {:?}", deg(&plan.q_pre_grasp));
    println!("q at E (deg): {:?}", deg(&plan.q_grasp));
    let limits = trajectory::Limits::for_chain(
        &arm,
        trajectory::DEFAULT_VELOCITY,
        trajectory::DEFAULT_ACCELERATION,
    );
    for dt in [0.01, 0.001] {
        let v = plan.validate(&arm, &limits, dt, 1e-4)?;
        println!("dt {dt}: {v:?}");
    }
    // Shortest S -> P durations for v = 0.5 rad/s, a = 1 rad/s^2 on every joint,
    // against the time-optimal bang-coast-bang (trapezoid) bound for the same
    // limits: per joint T = dq/v + v/a if dq >= v^2/a, else 2 sqrt(dq/a).
    for profile in [trajectory::Profile::Cubic, trajectory::Profile::Quintic] {
        let s =
            trajectory::JointSegment::synchronised(&start, &plan.q_pre_grasp, profile, &limits)?;
        println!("synchronised {profile:?}: T = {:.4} s", s.period());
    }
    let (v, a) = (
        trajectory::DEFAULT_VELOCITY,
        trajectory::DEFAULT_ACCELERATION,
    );
    let t_opt = start
        .iter()
        .zip(&plan.q_pre_grasp)
        .map(|(x, y)| {
            let d = (y - x).abs();
            if d >= v * v / a {
                d / v + v / a
            } else {
                2.0 * (d / a).sqrt()
            }
        })
        .fold(0.0, f64::max);
    println!("time-optimal without a jerk limit (trapezoid): T = {t_opt:.4} s");
    // The descent's distance from the line against the number of IK points.
    for n in [2usize, 3, 5, 10, 20, 50, 100] {
        let mut o = options.clone();
        o.points = n;
        o.line_tolerance = 1.0;
        let p = plan_grasp(&arm, &start, &target, &Scene::default(), &o)?;
        let descend = p
            .segments()
            .iter()
            .find(|s| s.kind == trajectory::SegmentKind::Descend)
            .unwrap();
        if let trajectory::Motion::Line(l) = &descend.motion {
            println!(
                "N = {n:3}: spline off the line by {:.3e} m, descend T = {:.3} s",
                l.max_deviation(&arm, 32)?,
                l.period()
            );
        }
    }
    Ok(())
}
