//! Restarts and iterations of the numeric IK on random reachable targets of an
//! arm.json arm: `cargo run --release -p boxgrasp-kinematics --features serde
//! --example ik_stats -- ARMS.json NAME [N] [TABLE]` (TABLE: warm-start
//! table size, 0 = none).

use kinematics::{Arm, IkOptions, IkSolver};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (path, name) = (args.get(1).ok_or("ARMS.json")?, args.get(2).ok_or("NAME")?);
    let n: usize = args.get(3).map_or(Ok(300), |s| s.parse())?;
    let table: usize = args.get(4).map_or(Ok(0), |s| s.parse())?;
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let arm = Arm::from_json(&v[name.as_str()])?;
    let c = &arm.chain;
    let solver = (table > 0)
        .then(|| IkSolver::new(c.clone(), arm.mode, table, 0))
        .transpose()?;
    let mut state = 12345u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let opts = IkOptions::default().with_tolerance(1e-7, 1e-7);
    let (mut restarts, mut iters, mut fails) = (Vec::new(), Vec::new(), 0);
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        let q: Vec<f64> = c
            .joints()
            .iter()
            .map(|j| j.limits.0 + (j.limits.1 - j.limits.0) * rnd())
            .collect();
        let s: Vec<f64> = c
            .joints()
            .iter()
            .map(|j| j.limits.0 + (j.limits.1 - j.limits.0) * rnd())
            .collect();
        let t = c.fk(&q)?;
        let result = match &solver {
            Some(solver) => solver.solve(&t, &s, &opts),
            None => c.ik(&t, &s, arm.mode, &opts),
        };
        match result {
            Ok(sol) => {
                restarts.push(sol.restarts);
                iters.push(sol.iterations);
            }
            Err(_) => fails += 1,
        }
    }
    let per = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    restarts.sort_unstable();
    iters.sort_unstable();
    let first = restarts.iter().filter(|&&r| r == 0).count();
    println!(
        "{name}: {per:.1} us/solve mean, fails {fails}, first attempt ok {first}/{n}, restarts median {} p90 {}, final-attempt iterations median {} p90 {}",
        restarts[restarts.len() / 2],
        restarts[restarts.len() * 9 / 10],
        iters[iters.len() / 2],
        iters[iters.len() * 9 / 10]
    );
    Ok(())
}
