//! `grasp plan`: the two-stage grasp motion (`../shared/DESIGN.md`), written as
//! PLAN.json and optionally plotted like the paper's Fig. 13.

use std::path::PathBuf;

use kinematics::nalgebra::Vector3;
use kinematics::{Arm, SerialChain};
use serde_json::{Value, json};
use trajectory::{
    Adjustment, DEFAULT_ACCELERATION, DEFAULT_VELOCITY, GraspTarget, Limits, Plan, PlanOptions,
    Profile, Scene, ToolOrientation, plan_grasp,
};

use crate::cli_error::CliError;
use crate::plot::{PALETTE, Panel, Series, render};

/// Arguments of `grasp plan`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// `eod5` (the paper's arm), an arm.json file, or a .urdf file (the chain
    /// from its root to its only leaf).
    #[arg(long)]
    arm: String,
    /// Start joints Q1,..,Qn: radians, or degrees with --deg.
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// --start is in degrees.
    #[arg(long)]
    deg: bool,
    /// Grasp point E = X,Y,Z in the arm's base frame, metres.
    #[arg(long, allow_hyphen_values = true)]
    target: String,
    /// d, the target's height: P = E + d z, metres.
    #[arg(long, default_value_t = 0.10)]
    height: f64,
    /// IK points on the line P -> E.
    #[arg(long, default_value_t = 20)]
    points: usize,
    /// Period of the approach S -> P, seconds (default: the shortest the limits allow).
    #[arg(long)]
    period: Option<f64>,
    /// Approach shape: cubic (the paper's) or quintic.
    #[arg(long, default_value = "cubic")]
    profile: String,
    /// Joint velocity limit, rad/s.
    #[arg(long, default_value_t = DEFAULT_VELOCITY)]
    max_velocity: f64,
    /// Joint acceleration limit, rad/s^2.
    #[arg(long, default_value_t = DEFAULT_ACCELERATION)]
    max_acceleration: f64,
    /// Sample period of PLAN.json, seconds.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// PLAN.json to write.
    #[arg(long)]
    out: PathBuf,
    /// PNG of joint angles and velocities over time and the tool path.
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn bad(msg: impl Into<String>) -> CliError {
    CliError::usage(msg)
}

/// Comma-separated finite numbers.
fn numbers(what: &str, s: &str) -> Result<Vec<f64>, CliError> {
    s.split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("--{what}: {t:?} is not a finite number")))
        })
        .collect()
}

/// `eod5`, an arm.json file or a .urdf file.
pub(crate) fn load_arm(spec: &str) -> Result<SerialChain, CliError> {
    if spec == "eod5" {
        return Ok(SerialChain::eod5());
    }
    let text = std::fs::read_to_string(spec).map_err(|e| {
        bad(format!(
            "--arm: cannot read {spec}: {e} (use eod5 or an arm.json file)"
        ))
    })?;
    if spec.ends_with(".urdf") {
        return SerialChain::from_urdf(&text, None, None)
            .map_err(|e| bad(format!("--arm {spec}: {e}")));
    }
    let v: Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("--arm {spec}: not JSON: {e}")))?;
    Arm::from_json(&v)
        .map(|a| a.chain)
        .map_err(|e| bad(format!("--arm {spec}: {e}")))
}

/// Plans, writes PLAN.json (and the plot); prints a one-line JSON summary.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    let chain = load_arm(&args.arm)?;
    let mut start = numbers("start", &args.start)?;
    if args.deg {
        start.iter_mut().for_each(|v| *v = v.to_radians());
    }
    if start.len() != chain.dof() {
        return Err(bad(format!(
            "--start has {} values, the arm has {} joints",
            start.len(),
            chain.dof()
        )));
    }
    let e = numbers("target", &args.target)?;
    let [x, y, z] = e[..] else {
        return Err(bad("--target needs X,Y,Z"));
    };
    let profile = match args.profile.as_str() {
        "cubic" => Profile::Cubic,
        "quintic" => Profile::Quintic,
        other => return Err(bad(format!("--profile: {other:?} is not cubic or quintic"))),
    };
    let limits = Limits::for_chain(&chain, args.max_velocity, args.max_acceleration);
    let mut options = PlanOptions::default();
    options.profile = profile;
    options.approach_period = args.period;
    options.points = args.points;
    options.limits = Some(limits.clone());
    let target = GraspTarget {
        position: Vector3::new(x, y, z),
        height: args.height,
        orientation: ToolOrientation::default(),
    };
    let plan = plan_grasp(&chain, &start, &target, &Scene::default(), &options)
        .map_err(|e| bad(e.to_string()))?;
    let check = plan
        .validate(&chain, &limits, args.dt, options.line_tolerance)
        .map_err(|e| bad(e.to_string()))?;
    let doc = plan_json(&plan, args.dt)?;
    std::fs::write(
        &args.out,
        serde_json::to_string(&doc).unwrap_or_default() + "\n",
    )
    .map_err(|e| CliError::failure(format!("cannot write {}: {e}", args.out.display())))?;
    if let Some(path) = &args.plot {
        plot(&chain, &plan, args.dt)?
            .save(path)
            .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))?;
    }
    let raised: Vec<f64> = plan
        .adjustments
        .iter()
        .map(|Adjustment::RaisedPreGrasp { by, .. }| *by)
        .collect();
    println!(
        "{}",
        json!({
            "duration_s": plan.duration(),
            "segments": doc["segments"],
            "samples": doc["samples"].as_array().map_or(0, Vec::len),
            "q_pre_grasp": plan.q_pre_grasp,
            "q_grasp": plan.q_grasp,
            "pre_grasp": plan.pre_grasp.as_slice(),
            "raised_m": raised,
            "peak_velocity_ratio": check.velocity_ratio,
            "peak_acceleration_ratio": check.acceleration_ratio,
            "line_deviation_m": check.line_deviation,
        })
    );
    Ok(())
}

/// PLAN.json: `{"joints", "samples": [{"t", "q", "qd", "qdd", "segment"}], "segments": [{"name", "t0", "t1"}]}`.
pub(crate) fn plan_json(plan: &Plan, dt: f64) -> Result<Value, CliError> {
    let s = plan.sample(dt).map_err(|e| bad(e.to_string()))?;
    let samples: Vec<Value> = (0..s.len())
        .map(|i| {
            json!({
                "t": s.t[i],
                "q": s.q(i),
                "qd": s.qd(i),
                "qdd": s.qdd(i),
                "segment": plan.segments()[s.segment[i]].kind.name(),
            })
        })
        .collect();
    let segments: Vec<Value> = plan
        .segments()
        .iter()
        .map(|g| json!({"name": g.kind.name(), "t0": g.t0, "t1": g.t1}))
        .collect();
    Ok(json!({
        "joints": plan.joints(),
        "samples": samples,
        "segments": segments,
        "pre_grasp": plan.pre_grasp.as_slice(),
        "grasp": plan.grasp.as_slice(),
    }))
}

/// Joint angles and velocities over time (degrees, labelled), and the tool's
/// height against its horizontal distance from the base (the arm's side view).
pub(crate) fn plot(chain: &SerialChain, plan: &Plan, dt: f64) -> Result<image::RgbImage, CliError> {
    let s = plan.sample(dt).map_err(|e| bad(e.to_string()))?;
    let series = |f: &dyn Fn(usize, usize) -> f64| -> Vec<Series> {
        (0..s.dof)
            .map(|j| Series {
                label: plan.joints()[j].replace('_', " "),
                points: (0..s.len()).map(|i| (s.t[i], f(i, j))).collect(),
                colour: PALETTE[j % PALETTE.len()],
            })
            .collect()
    };
    let markers: Vec<f64> = plan.segments().iter().skip(1).map(|g| g.t0).collect();
    let angles = Panel {
        title: "JOINT ANGLES".into(),
        x_label: "T (S)".into(),
        y_label: "DEG".into(),
        series: series(&|i, j| s.q(i)[j].to_degrees()),
        markers: markers.clone(),
        equal_axes: false,
    };
    let velocities = Panel {
        title: "JOINT VELOCITIES".into(),
        x_label: "T (S)".into(),
        y_label: "DEG/S".into(),
        series: series(&|i, j| s.qd(i)[j].to_degrees()),
        markers,
        equal_axes: false,
    };
    let mut path = Vec::with_capacity(s.len());
    for i in 0..s.len() {
        let p = chain
            .fk(s.q(i))
            .map_err(|e| bad(e.to_string()))?
            .translation
            .vector;
        path.push((p.x.hypot(p.y), p.z));
    }
    let tool = Panel {
        title: "TOOL PATH (SIDE VIEW)".into(),
        x_label: "DISTANCE FROM WAIST AXIS (M)".into(),
        y_label: "Z (M)".into(),
        series: vec![Series {
            label: "tool".into(),
            points: path,
            colour: PALETTE[3],
        }],
        markers: Vec::new(),
        equal_axes: true,
    };
    Ok(render(&[angles, velocities, tool], 960, 300))
}
