//! Warm starts for the numeric IK: a table of sampled configurations and their
//! tool poses, searched for the entries nearest a target.
//!
//! Levenberg-Marquardt from a random configuration reaches a 6-D target about
//! one time in three (measured with `examples/ik_stats.rs` on Puma560, UR5 and
//! Panda, 4000 targets: 36, 37, 34 % of first attempts), so most of a solve
//! from a random seed goes into attempts that fail. From the sampled
//! configuration whose tool pose is nearest the target, 63-67 % of first
//! attempts succeed with a table of 128 (the default: larger tables find
//! closer starts but cost more to search than they save; 128 was the fastest
//! of 64-4096 measured), and in fewer steps (median 6 instead of 8-9). An
//! [`IkSolver`] keeps such a table for
//! one chain and one mode and starts from the candidates nearest the target in
//! task space, the caller's seed among them: a seed that is already close (the
//! previous point of a path) is tried first, a random one after the table's
//! better guesses. Random restarts follow as with [`SerialChain::ik`].
//!
//! Distances compare the tool position and, in metres too, the axes the mode
//! constrains, scaled by a quarter of the table's RMS tool radius (a rotation
//! of 1 rad weighs like a move of a quarter of the arm's reach).

use nalgebra::Isometry3;

use crate::chain::{Frame, MAX_JOINTS, SerialChain};
use crate::error::{Error, Result};
use crate::ik::{IkMode, IkOptions, IkSolution, Start, checked_target};

/// Table entries a solver draws by default.
pub const DEFAULT_TABLE_SIZE: usize = 128;
/// Candidates taken from the table per solve (besides the seed).
const CANDIDATES: usize = 8;
/// Coordinates of a key: position, then up to two axes of three.
const KEY: usize = 9;

/// Numeric IK for one chain and mode, with a table of warm starts.
///
/// ```
/// use kinematics::{IkMode, IkOptions, IkSolver, SerialChain, ToolAxis};
/// let arm = SerialChain::eod5();
/// let mode = IkMode::PositionAndAxis(ToolAxis::Z);
/// let solver = IkSolver::new(arm.clone(), mode, 1024, 7)?;
/// let q0 = [0.3, -0.8, 1.2, -0.4, 0.1];
/// let target = arm.fk(&q0)?;
/// let sol = solver.solve(&target, &[0.0; 5], &IkOptions::default())?;
/// let reached = arm.fk(&sol.q)?;
/// assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9);
/// # Ok::<(), kinematics::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: SerialChain,
    mode: IkMode,
    /// Sampled configurations, `dof` values each.
    qs: Vec<f64>,
    /// Their tool frames, and Jacobians (`dof` columns each): an attempt from
    /// an entry starts without a kinematics pass.
    frames: Vec<Frame>,
    jacobians: Vec<[f64; 6]>,
    /// Their keys, coordinate by coordinate (so a scan vectorises).
    keys: [Vec<f32>; KEY],
    /// Metres per unit of axis difference.
    axis_weight: f64,
}

impl IkSolver {
    /// A solver for `chain` and `mode` with `table_size` configurations drawn
    /// uniformly within the joint limits (unlimited joints within ±2π) from
    /// `seed`. Building costs one forward kinematics and Jacobian per entry
    /// (kept, so an attempt from an entry starts without one).
    ///
    /// # Errors
    /// [`Error::InvalidModel`] if `table_size` is 0.
    pub fn new(chain: SerialChain, mode: IkMode, table_size: usize, seed: u64) -> Result<Self> {
        if table_size == 0 {
            return Err(Error::InvalidModel {
                reason: "an IK table needs at least one entry".into(),
            });
        }
        let n = chain.dof();
        let mut rng = crate::rng::SplitMix64::new(seed);
        let mut qs = Vec::with_capacity(table_size * n);
        let mut frames = Vec::with_capacity(table_size);
        let mut jacobians = Vec::with_capacity(table_size * n);
        let mut jac = [[0.0; 6]; MAX_JOINTS];
        for _ in 0..table_size {
            let start = qs.len();
            qs.resize(start + n, 0.0);
            chain.random_configuration(&mut rng, &mut qs[start..]);
            frames.push(chain.jacobian_frame(&qs[start..], &mut jac));
            jacobians.extend_from_slice(&jac[..n]);
        }
        // A quarter of the RMS distance of the tool positions from their mean.
        let mean = frames.iter().map(|f| f.p).sum::<nalgebra::Vector3<f64>>() / table_size as f64;
        let rms = (frames
            .iter()
            .map(|f| (f.p - mean).norm_squared())
            .sum::<f64>()
            / table_size as f64)
            .sqrt();
        let axis_weight = 0.25 * rms.max(1e-3);
        let mut keys: [Vec<f32>; KEY] = Default::default();
        for f in &frames {
            let k = key(f, mode, axis_weight);
            for (c, v) in keys.iter_mut().zip(k) {
                c.push(v);
            }
        }
        Ok(Self {
            chain,
            mode,
            qs,
            frames,
            jacobians,
            keys,
            axis_weight,
        })
    }

    /// The chain.
    #[must_use]
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// The mode the table was keyed for.
    #[must_use]
    pub fn mode(&self) -> IkMode {
        self.mode
    }

    /// Inverse kinematics of `target`: attempts from the caller's `seed` and
    /// the table's entries nearest the target, nearest first, then from
    /// `options.restarts` random configurations.
    ///
    /// # Errors
    /// [`Error::JointCount`] / [`Error::NotFinite`] for a bad seed or target;
    /// [`Error::Unreachable`] with the closest configuration found when no
    /// attempt meets the tolerances.
    pub fn solve(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        options: &IkOptions,
    ) -> Result<IkSolution> {
        self.chain.check(seed)?;
        let t = checked_target(target)?;
        let kt = key(&t, self.mode, self.axis_weight);
        let (near, len) = self.nearest(&kt);
        let near = &near[..len];
        let seed_d = dist2(
            &key(&self.chain.fk_frame(seed), self.mode, self.axis_weight),
            &kt,
        );
        // The seed goes where its distance puts it among the candidates.
        let n = self.chain.dof();
        let at = near.iter().take_while(|c| c.0 <= seed_d).count();
        let table = |c: &(f32, usize)| Start {
            q: &self.qs[c.1 * n..(c.1 + 1) * n],
            known: Some((&self.frames[c.1], &self.jacobians[c.1 * n..(c.1 + 1) * n])),
        };
        let starts = near[..at]
            .iter()
            .map(table)
            .chain(std::iter::once(Start::at(seed)))
            .chain(near[at..].iter().map(table));
        self.chain.search(&t, self.mode, options, starts)
    }

    /// The [`CANDIDATES`] entries nearest `kt` (fewer in a smaller table), as
    /// (squared distance, index), nearest first; ties go to the lower index.
    /// A fixed buffer and its length: no allocation per solve.
    fn nearest(&self, kt: &[f32; KEY]) -> ([(f32, usize); CANDIDATES], usize) {
        const BLOCK: usize = 64;
        let m = self.keys[0].len();
        let mut best = [(f32::INFINITY, usize::MAX); CANDIDATES];
        let mut len = 0;
        let mut d = [0.0f32; BLOCK];
        for b0 in (0..m).step_by(BLOCK) {
            let n = BLOCK.min(m - b0);
            d[..n].fill(0.0);
            for (c, col) in self.keys.iter().enumerate() {
                for (dl, &v) in d[..n].iter_mut().zip(&col[b0..b0 + n]) {
                    let e = v - kt[c];
                    *dl += e * e;
                }
            }
            // Most blocks hold no candidate: one vectorised minimum skips them
            // (the worst kept is infinite until the buffer is full).
            let worst = best[CANDIDATES - 1].0;
            if d[..n].iter().fold(f32::INFINITY, |m, &v| m.min(v)) >= worst {
                continue;
            }
            for (l, &dl) in d[..n].iter().enumerate() {
                if len < CANDIDATES || dl < best[CANDIDATES - 1].0 {
                    let at = best[..len].partition_point(|c| c.0 <= dl);
                    best.copy_within(at..CANDIDATES - 1, at + 1);
                    best[at] = (dl, b0 + l);
                    len = (len + 1).min(CANDIDATES);
                }
            }
        }
        (best, len)
    }
}

/// The key of a tool frame: position, then the axes `mode` constrains times
/// `w` (zeros where it constrains none).
fn key(f: &Frame, mode: IkMode, w: f64) -> [f32; KEY] {
    let mut k = [0.0f32; KEY];
    for (kc, &p) in k.iter_mut().zip(f.p.iter()) {
        *kc = p as f32;
    }
    let mut buf = [2, 0];
    let axes: &[usize] = match mode {
        IkMode::Position => &[],
        IkMode::Pose => &buf,
        IkMode::PositionAndAxis(axis) => {
            buf[0] = axis.index();
            &buf[..1]
        }
    };
    for (slot, &a) in axes.iter().enumerate() {
        for c in 0..3 {
            k[3 + 3 * slot + c] = (w * f.r[(c, a)]) as f32;
        }
    }
    k
}

fn dist2(a: &[f32; KEY], b: &[f32; KEY]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}
