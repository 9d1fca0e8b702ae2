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
    Ok(())
}
