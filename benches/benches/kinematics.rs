//! Kinematics: FK, Jacobian, closed-form eod5 IK and numeric IK (plain and with
//! the warm-start table) on the shipped arms (seeded random configurations
//! within limits).

use std::hint::black_box;

use boxgrasp_benches::XorShift;
use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::nalgebra::Vector3;
use kinematics::{
    Arm, DEFAULT_TABLE_SIZE, EOD5_LIMITS, IkOptions, IkSolver, SerialChain, eod5_ik_nearest,
};

fn arms() -> Vec<(&'static str, Arm)> {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../../kinematics/tests/data/arms.json")).expect("json");
    ["puma560", "ur5", "panda", "eod5"]
        .into_iter()
        .map(|k| (k, Arm::from_json(&v[k]).expect("arm")))
        .collect()
}

fn random_q(c: &SerialChain, rng: &mut XorShift) -> Vec<f64> {
    c.joints()
        .iter()
        .map(|j| {
            let t = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            j.limits.0.max(-3.0) + (j.limits.1.min(3.0) - j.limits.0.max(-3.0)) * t
        })
        .collect()
}

fn kin(c: &mut Criterion) {
    let mut g = c.benchmark_group("kinematics");
    let mut rng = XorShift::new(21);
    for (name, arm) in arms() {
        let ch = &arm.chain;
        let qs: Vec<Vec<f64>> = (0..64).map(|_| random_q(ch, &mut rng)).collect();
        let mut i = 0;
        g.bench_function(format!("fk/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(ch.fk(&qs[i]))
            })
        });
        g.bench_function(format!("jacobian/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(ch.jacobian(&qs[i]))
            })
        });
        let targets: Vec<_> = qs.iter().map(|q| ch.fk(q).expect("valid")).collect();
        let seeds: Vec<Vec<f64>> = (0..64).map(|_| random_q(ch, &mut rng)).collect();
        let opts = IkOptions::default().with_tolerance(1e-7, 1e-7);
        g.bench_function(format!("ik_numeric/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                black_box(ch.ik(&targets[i], &seeds[i], arm.mode, &opts).is_ok())
            })
        });
        let solver = IkSolver::new(ch.clone(), arm.mode, DEFAULT_TABLE_SIZE, 0).expect("table");
        g.bench_function(format!("ik_table/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                black_box(solver.solve(&targets[i], &seeds[i], &opts).is_ok())
            })
        });
    }
    let eod5 = SerialChain::eod5();
    let targets: Vec<_> = (0..64)
        .map(|_| {
            let t = eod5.fk(&random_q(&eod5, &mut rng)).expect("valid");
            (t.translation.vector, t.rotation * Vector3::z())
        })
        .collect();
    let mut i = 0;
    g.bench_function("ik_closed_form/eod5", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(eod5_ik_nearest(
                &targets[i].0,
                &targets[i].1,
                &[0.0; 5],
                &EOD5_LIMITS,
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, kin);
criterion_main!(benches);
