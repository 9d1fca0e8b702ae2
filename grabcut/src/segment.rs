//! GrabCut (Rother, Kolmogorov & Blake, SIGGRAPH 2004; the paper's section II.A):
//! iterated graph cuts with Gaussian-mixture colour (+ depth) models.
//!
//! Energy (Eq. 1): `E(alpha, k, theta) = U + V`, with the region term
//! `U = sum_n D(alpha_n, k_n, theta, z_n)` (Eq. 2-3, see [`crate::gmm`]) and the
//! boundary term `V = gamma sum_{(m,n) neighbours} [alpha_m != alpha_n]
//! exp(-beta ||z_m - z_n||^2) / dist(m, n)` (Eq. 4), where
//! `beta = 1 / (2 <||z_m - z_n||^2>)` over the image's neighbour pairs (Eq. 5).
//!
//! Each iteration (after an initial k-means, fit, assignment and refit, as
//! OpenCV's first iteration does before its cut):
//! 1. region costs from the current models; t-links; min-cut on our
//!    Boykov-Kolmogorov grid solver, re-solved from the previous iteration's flow
//!    and search trees;
//! 2. each pixel's component on its side;
//! 3. both mixtures refitted from those assignments (Eq. 6).
//!
//! The energy after every cut is reported, and it never rises: a cut (whose
//! capacities are integers, scaled by [`CAPACITY_SCALE`]) that would raise the
//! exact energy is not taken, and a refit that raises it is undone and ends the
//! iteration (with the paper's [`DataTerm::BestComponent`] that cannot happen:
//! each step minimises the energy, and a component keeps its old parameters when
//! its regularised refit is worse). Iteration also stops when the labels no
//! longer change or the energy falls by less than `tolerance` (relative).
//!
//! Only the unknown pixels' bounding box becomes a graph. Pixels outside it are
//! hard labels: their n-links to the box are folded into the box pixels'
//! t-links. That changes no cut: a hard label's t-link (9 gamma) is larger than
//! the sum of all its n-links (at most gamma (4 + 4/sqrt 2) = 6.83 gamma).
//!
//! Departures from OpenCV's `grabCut`: the iteration stops when the energy
//! stops falling (OpenCV runs exactly the count it is given); a refit or cut
//! that would raise the energy is not taken; only the box is a graph (the same
//! cut); k-means is seeded by our own generator (so results equal OpenCV's only
//! up to its seed-level variation). The paper's literal region term is an option
//! ([`DataTerm::BestComponent`]).

use std::ops::Deref;

use image::{GrayImage, ImageBuffer, Luma, Rgb};

use crate::error::{Error, Result};
use crate::feature::{Feature, has_depth};
use crate::gmm::{Gmm, Stats};
use crate::kmeans::{KMeansParams, kmeans_copies};
use crate::maxflow::{GridConnectivity, GridGraph, MaxFlow};
use crate::palette::Palette;
use crate::parallel::{for_chunks_mut, map_blocks, map_chunks};
use crate::score::Scorer;
use crate::support::{fit_support_plane, neighbourhood};
use crate::weights::{Weights, forward_steps, step};

/// Energies are turned into i32 capacities at this many units per energy unit.
pub const CAPACITY_SCALE: f64 = 1000.0;
/// Rows per block of the row-parallel loops.
const ROW_BLOCK: usize = 16;
/// Columns per block of [`transposed_with`].
const TRANSPOSE_COLUMNS: usize = 16;
/// Largest t-link difference kept, in energy units (beyond it the pixel's side
/// is certain anyway).
const TLINK_CLAMP: f64 = 1000.0;

/// An energy (>= 0) as an integer capacity: `v * CAPACITY_SCALE` rounded, as
/// the truncation of `v * CAPACITY_SCALE + 0.5` (the same but within an ulp of
/// a half; `f64::round` is a libm call on the baseline target, and this runs
/// for every pixel and pair). Past `i32::MAX` it saturates, and
/// the solver's overflow checks see the sum.
#[inline]
fn to_capacity(v: f64) -> i32 {
    (v * CAPACITY_SCALE + 0.5) as i32
}

/// A pixel's label, as OpenCV's mask values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Label {
    /// Background for sure (never relabelled).
    Background = 0,
    /// Foreground for sure (never relabelled).
    Foreground = 1,
    /// Probably background (free to change).
    ProbablyBackground = 2,
    /// Probably foreground (free to change).
    ProbablyForeground = 3,
}

impl Label {
    /// The label of an OpenCV mask value 0..=3.
    #[must_use]
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(Self::Background),
            1 => Some(Self::Foreground),
            2 => Some(Self::ProbablyBackground),
            3 => Some(Self::ProbablyForeground),
            _ => None,
        }
    }

    /// Whether the label is (probably) foreground.
    #[must_use]
    pub fn is_foreground(self) -> bool {
        (self as u8) & 1 == 1
    }

    /// Whether GrabCut may change the label.
    #[must_use]
    pub fn is_free(self) -> bool {
        (self as u8) >= 2
    }
}

/// A box in pixels: columns `x..x + width`, rows `y..y + height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Rect {
    /// A box from its top-left corner and size.
    #[must_use]
    pub const fn new(x: u32, y: u32, width: u32, height: u32) -> Self {
        Self {
            x,
            y,
            width,
            height,
        }
    }

    /// The box clipped to a `width` x `height` image.
    ///
    /// # Errors
    /// [`Error::EmptyBox`] if the box has no area; [`Error::BoxOutsideImage`] if
    /// no pixel of it is in the image.
    pub fn clip(&self, width: u32, height: u32) -> Result<Rect> {
        if self.width == 0 || self.height == 0 {
            return Err(Error::EmptyBox {
                width: self.width,
                height: self.height,
            });
        }
        if self.x >= width || self.y >= height {
            return Err(Error::BoxOutsideImage {
                x: self.x,
                y: self.y,
                image_width: width,
                image_height: height,
            });
        }
        let x1 = (u64::from(self.x) + u64::from(self.width)).min(u64::from(width)) as u32;
        let y1 = (u64::from(self.y) + u64::from(self.height)).min(u64::from(height)) as u32;
        Ok(Rect::new(self.x, self.y, x1 - self.x, y1 - self.y))
    }
}

/// How the region term scores a pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DataTerm {
    /// OpenCV's choice (the default): t-links `-ln sum_k pi_k N_k`, the whole
    /// mixture's cost, and components assigned by `argmax_k N_k`. Measured on the
    /// GrabCut and DAVIS sets it errs a little less than [`Self::BestComponent`]
    /// (4.28 vs 4.45 % and 4.04 vs 4.05 % of the pixels, 5 iterations).
    #[default]
    Mixture,
    /// The paper's Eq. 3 taken literally: `D = min_k D_k` with `-ln pi_k`
    /// included, and components assigned by the same `argmin`; every step then
    /// minimises one energy, and a component keeps its old parameters when a
    /// regularised refit would be worse.
    BestComponent,
}

/// The pixel neighbourhood of the boundary term and the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Neighbourhood {
    /// 4-connected.
    Four,
    /// 8-connected, diagonals weighted 1/sqrt(2) (OpenCV's choice).
    #[default]
    Eight,
}

/// GrabCut options; the defaults are OpenCV's where OpenCV has a choice.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct GrabCutParams {
    /// Gaussian components per mixture (5).
    pub components: usize,
    /// Boundary weight gamma (50).
    pub gamma: f64,
    /// Iterations at most (10; OpenCV runs exactly the count it is given).
    pub max_iterations: usize,
    /// Stop when the energy falls by less than this fraction of itself (1e-4).
    pub tolerance: f64,
    /// Neighbourhood (8).
    pub neighbourhood: Neighbourhood,
    /// Region term (OpenCV's mixture costs).
    pub data_term: DataTerm,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
    /// Lloyd iterations of the initial k-means (10, as OpenCV).
    pub kmeans_iterations: usize,
    /// Depth feature units per metre (1000: one unit per millimetre, comparable
    /// to one grey level of colour). Used only with a depth image.
    pub depth_weight: f64,
    /// Whether depth differences enter the boundary term too (they do by default).
    pub depth_in_boundary: bool,
    /// What the depth feature measures.
    pub depth_feature: DepthFeature,
    /// Largest image accepted, pixels (4096 x 4096 = 16 777 216). Larger images
    /// are refused up front with [`Error::ImageTooLarge`]: GrabCut holds about
    /// 76 bytes a pixel at its peak (features, labels, the graph), so this
    /// bounds its memory (measured: see the crate README).
    pub max_pixels: u64,
}

/// The depth feature of the RGB-D mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DepthFeature {
    /// Height in front of the support plane along the view ray, in metres times
    /// `depth_weight`: `z_plane(u, v) - z`. The plane is fitted to the depth
    /// around the box (RANSAC on inverse depth, which is linear in the pixel for
    /// any plane, so no intrinsics are needed) and trusted only near the box;
    /// without a plane the raw depth is used. The default: a target stands out of
    /// its table, while the table's own depth spans a range.
    #[default]
    AboveSupport,
    /// The raw depth.
    Raw,
}

impl Default for GrabCutParams {
    fn default() -> Self {
        Self {
            components: 5,
            gamma: 50.0,
            max_iterations: 10,
            tolerance: 1e-4,
            neighbourhood: Neighbourhood::Eight,
            data_term: DataTerm::Mixture,
            seed: 0,
            kmeans_iterations: 10,
            depth_weight: 1000.0,
            depth_in_boundary: true,
            depth_feature: DepthFeature::AboveSupport,
            max_pixels: 4096 * 4096,
        }
    }
}

impl GrabCutParams {
    /// With another iteration limit.
    #[must_use]
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// With another region term.
    #[must_use]
    pub fn with_data_term(mut self, d: DataTerm) -> Self {
        self.data_term = d;
        self
    }
}

/// A registered depth image: `raw * scale` metres, 0 = no reading.
#[derive(Debug, Clone, Copy)]
pub struct Depth<'a, C> {
    /// The depth image (same size as the colour image).
    pub image: &'a ImageBuffer<Luma<u16>, C>,
    /// Metres per unit (0.001 for millimetres).
    pub scale: f64,
}

/// How the labels start.
#[derive(Debug, Clone, Copy)]
pub enum Init<'a> {
    /// Outside: background for sure; inside: probably foreground.
    Rect(Rect),
    /// OpenCV-style label mask (values 0..=3, see [`Label`]), e.g. a previous
    /// result with the operator's strokes added.
    Mask(&'a GrayImage),
}

/// The result of [`grabcut`].
#[derive(Debug, Clone)]
pub struct Segmentation {
    width: u32,
    height: u32,
    labels: Vec<Label>,
    energies: Vec<f64>,
    converged: bool,
    background: Gmm,
    foreground: Gmm,
}

impl Segmentation {
    /// Labels, row-major.
    #[must_use]
    pub fn labels(&self) -> &[Label] {
        &self.labels
    }

    /// The label mask as OpenCV writes it (values 0..=3): feed it back through
    /// [`Init::Mask`] to refine.
    #[must_use]
    pub fn label_image(&self) -> GrayImage {
        let data = self.labels.iter().map(|&l| l as u8).collect();
        GrayImage::from_raw(self.width, self.height, data).expect("one label per pixel")
    }

    /// The foreground as a 0/255 mask.
    #[must_use]
    pub fn mask(&self) -> GrayImage {
        let data = self
            .labels
            .iter()
            .map(|l| if l.is_foreground() { 255 } else { 0 })
            .collect();
        GrayImage::from_raw(self.width, self.height, data).expect("one label per pixel")
    }

    /// The number of foreground pixels.
    #[must_use]
    pub fn foreground_pixels(&self) -> usize {
        self.labels.iter().filter(|l| l.is_foreground()).count()
    }

    /// The energy after each iteration (after its cut and refit).
    #[must_use]
    pub fn energies(&self) -> &[f64] {
        &self.energies
    }

    /// The number of iterations run.
    #[must_use]
    pub fn iterations(&self) -> usize {
        self.energies.len()
    }

    /// Whether iteration stopped because the energy no longer fell (rather than
    /// at the iteration limit).
    #[must_use]
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// The background model.
    #[must_use]
    pub fn background_model(&self) -> &Gmm {
        &self.background
    }

    /// The foreground model.
    #[must_use]
    pub fn foreground_model(&self) -> &Gmm {
        &self.foreground
    }
}

/// Segments an image with GrabCut.
///
/// ```
/// use grabcut::{grabcut, GrabCutParams, Init, Rect};
/// use image::{Rgb, RgbImage};
/// // A red square on a blue background.
/// let img = RgbImage::from_fn(40, 30, |x, y| {
///     if (12..28).contains(&x) && (8..22).contains(&y) { Rgb([220, 30, 30]) } else { Rgb([20, 40, 200]) }
/// });
/// let seg = grabcut::<Vec<u8>, Vec<u16>>(&img, None, Init::Rect(Rect::new(8, 4, 26, 22)), &GrabCutParams::default())?;
/// assert_eq!(seg.foreground_pixels(), 16 * 14);
/// assert!(seg.energies().windows(2).all(|e| e[1] <= e[0]));
/// # Ok::<(), grabcut::Error>(())
/// ```
///
/// # Errors
/// [`Error::EmptyBox`], [`Error::BoxOutsideImage`], [`Error::NoBackground`] (the
/// box covers the whole image, or the mask has no background pixel),
/// [`Error::NoForeground`] (no foreground pixel), [`Error::DimensionMismatch`]
/// (depth or mask of another size), [`Error::InvalidLabel`] (a mask value above
/// 3), [`Error::NoValidDepth`] (a depth image without any reading),
/// [`Error::ImageTooLarge`] (more pixels than `params.max_pixels`),
/// [`Error::InvalidParameter`] (zero components, a non-finite gamma or depth
/// weight, an empty image).
pub fn grabcut<C, D>(
    image: &ImageBuffer<Rgb<u8>, C>,
    depth: Option<Depth<'_, D>>,
    init: Init<'_>,
    params: &GrabCutParams,
) -> Result<Segmentation>
where
    C: Deref<Target = [u8]>,
    D: Deref<Target = [u16]>,
{
    let (width, height) = image.dimensions();
    check_params(params, width, height)?;
    let labels = initial_labels(init, width, height)?;
    let features = features(image, depth, params, &labels)?;
    let mut state = State::new(width, height, features, labels, params)?;
    state.run(params)?;
    Ok(state.finish())
}

fn check_params(p: &GrabCutParams, width: u32, height: u32) -> Result<()> {
    let bad = |name: &'static str, value: f64| Err(Error::InvalidParameter { name, value });
    if width == 0 || height == 0 {
        return bad("image size", 0.0);
    }
    if u64::from(width) * u64::from(height) > p.max_pixels {
        return Err(Error::ImageTooLarge {
            width,
            height,
            limit: p.max_pixels,
        });
    }
    if p.components == 0 || p.components > 16 {
        return bad("components", p.components as f64);
    }
    if !(p.gamma.is_finite() && p.gamma >= 0.0) {
        return bad("gamma", p.gamma);
    }
    if !(p.depth_weight.is_finite() && p.depth_weight >= 0.0) {
        return bad("depth_weight", p.depth_weight);
    }
    if !(p.tolerance.is_finite() && p.tolerance >= 0.0) {
        return bad("tolerance", p.tolerance);
    }
    Ok(())
}

fn features<C, D>(
    image: &ImageBuffer<Rgb<u8>, C>,
    depth: Option<Depth<'_, D>>,
    p: &GrabCutParams,
    labels: &[Label],
) -> Result<Vec<Feature>>
where
    C: Deref<Target = [u8]>,
    D: Deref<Target = [u16]>,
{
    let (w, h) = image.dimensions();
    let n = w as usize * h as usize;
    let rgb = &image.as_raw()[..3 * n];
    // In parallel: writing fresh memory is mostly page faults.
    let mut f: Vec<Feature> = vec![[0.0; 4]; n];
    crate::parallel::for_chunks_mut(&mut f, |start, out| {
        for (o, c) in out.iter_mut().zip(rgb[3 * start..].chunks_exact(3)) {
            *o = [f32::from(c[0]), f32::from(c[1]), f32::from(c[2]), f32::NAN];
        }
    });
    if let Some(d) = depth {
        if d.image.dimensions() != (w, h) {
            return Err(Error::DimensionMismatch {
                what: "depth image",
                expected: (w, h),
                found: d.image.dimensions(),
            });
        }
        if !(d.scale.is_finite() && d.scale > 0.0) {
            return Err(Error::InvalidParameter {
                name: "depth scale",
                value: d.scale,
            });
        }
        let metres: Vec<f32> = d.image.as_raw()[..n]
            .iter()
            .map(|&raw| {
                if raw == 0 {
                    f32::NAN
                } else {
                    (f64::from(raw) * d.scale) as f32
                }
            })
            .collect();
        if metres.iter().all(|z| z.is_nan()) {
            return Err(Error::NoValidDepth);
        }
        let bbox = free_bbox(labels, w, h);
        let plane = match (p.depth_feature, bbox) {
            (DepthFeature::AboveSupport, Some(b)) => {
                fit_support_plane(&metres, w, h, b, p.seed).map(|pl| (pl, neighbourhood(b, w, h)))
            }
            _ => None,
        };
        for (i, (fi, &z)) in f.iter_mut().zip(&metres).enumerate() {
            if z.is_nan() {
                continue;
            }
            let value = match plane {
                Some((pl, near)) => {
                    let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
                    // The plane is a local model: far from the box its height says
                    // nothing, and is left out (as a missing reading).
                    if x < near.x
                        || y < near.y
                        || x >= near.x + near.width
                        || y >= near.y + near.height
                    {
                        continue;
                    }
                    match pl.depth_at(f64::from(x), f64::from(y)) {
                        Some(zp) => zp - f64::from(z),
                        None => continue,
                    }
                }
                None => f64::from(z),
            };
            fi[3] = (value * p.depth_weight) as f32;
        }
    }
    Ok(f)
}

/// The bounding box of the free pixels, if any.
fn free_bbox(labels: &[Label], width: u32, height: u32) -> Option<Rect> {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
    for y in 0..height {
        for x in 0..width {
            if labels[y as usize * width as usize + x as usize].is_free() {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
    }
    (x0 != u32::MAX).then(|| Rect::new(x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

fn initial_labels(init: Init<'_>, width: u32, height: u32) -> Result<Vec<Label>> {
    match init {
        Init::Rect(r) => {
            let r = r.clip(width, height)?;
            if r.width == width && r.height == height {
                return Err(Error::NoBackground);
            }
            let mut labels = vec![Label::Background; width as usize * height as usize];
            for y in r.y..r.y + r.height {
                let row = y as usize * width as usize;
                labels[row + r.x as usize..row + (r.x + r.width) as usize]
                    .fill(Label::ProbablyForeground);
            }
            Ok(labels)
        }
        Init::Mask(m) => {
            if m.dimensions() != (width, height) {
                return Err(Error::DimensionMismatch {
                    what: "label mask",
                    expected: (width, height),
                    found: m.dimensions(),
                });
            }
            m.as_raw()
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    Label::from_u8(v).ok_or(Error::InvalidLabel {
                        x: (i % width as usize) as u32,
                        y: (i / width as usize) as u32,
                        value: v,
                    })
                })
                .collect()
        }
    }
}

/// Grid direction index of a forward step in [`GridConnectivity`]'s order.
fn grid_dir(dx: i64, dy: i64) -> usize {
    match (dx, dy) {
        (1, 0) => 0,
        (0, 1) => 2,
        (1, 1) => 4,
        (1, -1) => 6,
        _ => 7, // (-1, 1)
    }
}

/// `f(r, c)` for every pixel of a box `bw` wide and `bh` high (row `r`,
/// column `c`), in the graph's node order, down the columns: the graph holds
/// the box transposed (see [`BoxGraph::new`]). Blocks of
/// [`TRANSPOSE_COLUMNS`] columns run in parallel, each row by row, so that
/// what `f` reads along a row and what is written down the columns stay in
/// cache.
fn transposed_with<T, F>(bw: usize, bh: usize, f: F) -> Vec<T>
where
    T: Copy + Default + Send,
    F: Fn(usize, usize) -> T + Sync + Send,
{
    let mut out = vec![T::default(); bw * bh];
    let mut blocks: Vec<(usize, &mut [T])> = out
        .chunks_mut(bh * TRANSPOSE_COLUMNS)
        .enumerate()
        .map(|(j, block)| (j * TRANSPOSE_COLUMNS, block))
        .collect();
    crate::parallel::map_each_mut(&mut blocks, |(c0, block)| {
        let columns = block.len() / bh;
        for r in 0..bh {
            for c in 0..columns {
                block[c * bh + r] = f(r, *c0 + c);
            }
        }
    });
    out
}

/// Sets the free labels of box `b` from the cut of its `graph` (the box
/// transposed, see [`BoxGraph::new`]): `rows` are the image rows of the
/// box, `width` pixels each. Returns the labels that changed (image indices,
/// ascending) and how many labels of the box are foreground. Blocks of
/// rows in parallel; a block's rows read the same cache lines of the graph
/// (its nodes run down the box's columns).
fn labels_from_cut(
    rows: &mut [Label],
    width: usize,
    b: Rect,
    graph: &GridGraph<i32>,
) -> (Vec<u32>, usize) {
    let (x0, y0, bw) = (b.x as usize, b.y as usize, b.width as usize);
    let mut blocks: Vec<(usize, &mut [Label])> = rows
        .chunks_mut(ROW_BLOCK * width)
        .enumerate()
        .map(|(i, block)| (i * ROW_BLOCK, block))
        .collect();
    let parts = crate::parallel::map_each_mut(&mut blocks, |(r0, block)| {
        let (mut changed, mut fg) = (Vec::new(), 0);
        for (r, row) in (*r0..).zip(block.chunks_mut(width)) {
            for (c, l) in row[x0..x0 + bw].iter_mut().enumerate() {
                if l.is_free() {
                    let new = if graph.in_sink_2d(r as u32, c as u32) {
                        Label::ProbablyBackground
                    } else {
                        Label::ProbablyForeground
                    };
                    if *l != new {
                        changed.push(((y0 + r) * width + x0 + c) as u32);
                    }
                    *l = new;
                }
                fg += usize::from(l.is_foreground());
            }
        }
        (changed, fg)
    });
    let fg = parts.iter().map(|p| p.1).sum();
    (parts.into_iter().flat_map(|p| p.0).collect(), fg)
}

/// The change of the region and of the boundary energy (Eq. 2-4) when the
/// pixels `changed` (ascending indices into `labels`, each a free pixel whose
/// side flipped) took their sides in `labels`; `before` holds the labels of
/// the pixels `off..` before. `cost(i, fg)` is pixel `i`'s region cost on a
/// side. Only the pairs with a changed pixel count: a pair of two changed
/// pixels keeps its cost (both flipped), one with a single changed pixel `p`
/// gains its weight if `p` now differs from its neighbour and loses it if not.
/// The sums run in chunks of `changed`, added in order.
#[allow(clippy::too_many_arguments)] // the energy's parts, each read once
fn energy_change<F>(
    labels: &[Label],
    (before, off): (&[Label], usize),
    changed: &[u32],
    cost: F,
    weights: &Weights,
    features: &[Feature],
    (w, h): (usize, usize),
    steps: &[(i64, i64, f64)],
) -> (f64, f64)
where
    F: Fn(usize, bool) -> f64 + Sync,
{
    let flipped = |i: usize| {
        i.checked_sub(off)
            .and_then(|j| before.get(j))
            .is_some_and(|b| b.is_foreground() != labels[i].is_foreground())
    };
    let parts = map_chunks(changed.len(), |a, b| {
        let (mut region, mut boundary) = (0.0, 0.0);
        for &i in &changed[a..b] {
            let i = i as usize;
            let (x, y, fg) = (i % w, i / w, labels[i].is_foreground());
            region += cost(i, fg) - cost(i, !fg);
            for (s, &(dx, dy, _)) in steps.iter().enumerate() {
                // The pair along step s from (x, y), then the one reaching it.
                let ahead = step(x, y, (dx, dy), w, h).map(|q| (q, (x, y)));
                let (bx, by) = (
                    x.wrapping_add_signed(-dx as isize),
                    y.wrapping_sub(dy as usize),
                );
                let behind = (bx < w && by < h).then_some(((bx, by), (bx, by)));
                for ((qx, qy), (sx, sy)) in ahead.into_iter().chain(behind) {
                    let q = qy * w + qx;
                    if flipped(q) {
                        continue;
                    }
                    let wq = weights.of(features, sx, sy, s);
                    if labels[q].is_foreground() != fg {
                        boundary += wq;
                    } else {
                        boundary -= wq;
                    }
                }
            }
        }
        (region, boundary)
    });
    parts
        .into_iter()
        .fold((0.0, 0.0), |(r, b), (ri, bi)| (r + ri, b + bi))
}

/// Pixels per palette entry and side outside `free`, the box of free pixels
/// (all of them when nothing is free): they keep their labels.
fn outside_counts(
    palette: &Palette,
    labels: &[Label],
    width: u32,
    free: Option<Rect>,
) -> Vec<[u32; 2]> {
    let mut outside = vec![[0u32; 2]; palette.len()];
    let w = width as usize;
    for (y, (entries, labels)) in palette.index.chunks(w).zip(labels.chunks(w)).enumerate() {
        // The row's part outside the free box: all of it, or the two sides of
        // the box.
        let (a, b) = match free {
            Some(r) if (r.y..r.y + r.height).contains(&(y as u32)) => {
                (r.x as usize, (r.x + r.width) as usize)
            }
            _ => (w, w),
        };
        count_sides(&mut outside, &entries[..a], &labels[..a]);
        count_sides(&mut outside, &entries[b..], &labels[b..]);
    }
    outside
}

/// Each palette entry's k-means component on either side
/// (`[background, foreground]`): k-means of each side's pixels, computed on
/// its palette entries, both sides at once (each has sequential steps, the
/// seeding's draws and the centre updates, that leave a core idle).
fn initial_components(palette: &Palette, labels: &[Label], p: &GrabCutParams) -> Vec<[u8; 2]> {
    // A side's palette entries (numbered locally) and the entry of each of
    // its pixels in pixel order, so that k-means draws its seeds from the
    // pixels as if it clustered them one by one.
    let side = |s: usize| {
        let mut local = vec![u32::MAX; palette.len()];
        let mut entries: Vec<usize> = Vec::new();
        let mut copies: Vec<u32> = Vec::new();
        for (&e, l) in palette.index.iter().zip(labels) {
            if usize::from(l.is_foreground()) != s {
                continue;
            }
            let e = e as usize;
            if local[e] == u32::MAX {
                local[e] = entries.len() as u32;
                entries.push(e);
            }
            copies.push(local[e]);
        }
        drop(local);
        let pts: Vec<Feature> = entries.iter().map(|&e| palette.colours[e]).collect();
        let km = KMeansParams {
            k: p.components,
            max_iterations: p.kmeans_iterations,
            seed: p.seed.wrapping_add(s as u64),
            ..KMeansParams::default()
        };
        (entries, kmeans_copies(&pts, &copies, &km))
    };
    let (bg, fg) = crate::parallel::join(|| side(0), || side(1));
    let mut comp = vec![[0u8; 2]; palette.len()];
    for (s, (entries, lab)) in [bg, fg].into_iter().enumerate() {
        for (&e, &l) in entries.iter().zip(&lab) {
            comp[e][s] = l;
        }
    }
    comp
}

/// Adds the pixels with palette entries `entries` and labels `labels` to
/// their entry's count on their side (`[background, foreground]`).
fn count_sides(counts: &mut [[u32; 2]], entries: &[u32], labels: &[Label]) {
    for (&e, l) in entries.iter().zip(labels) {
        counts[e as usize][usize::from(l.is_foreground())] += 1;
    }
}

/// The index, in an image `width` wide, of pixel `q` of box `b` (counted
/// row by row within the box).
fn box_to_image(b: Rect, width: usize, q: usize) -> usize {
    let bw = b.width as usize;
    (b.y as usize + q / bw) * width + b.x as usize + q % bw
}

/// `b` grown by one pixel on every side, within the image.
fn grown_by_one(b: Rect, width: u32, height: u32) -> Rect {
    let (x0, y0) = (b.x.saturating_sub(1), b.y.saturating_sub(1));
    let x1 = (b.x + b.width + 1).min(width);
    let y1 = (b.y + b.height + 1).min(height);
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}

/// Boundary energy of `labels` (a `w` x `h` image) over the pairs with at
/// least one pixel in `b` (Eq. 4). A function of its own, so that it can run
/// beside a cut.
fn boundary_in_box(
    labels: &[Label],
    weights: &Weights,
    features: &[Feature],
    (w, h): (usize, usize),
    steps: &[(i64, i64, f64)],
    b: Rect,
) -> f64 {
    let (x0, y0) = (b.x as usize, b.y as usize);
    let (bw, bh) = (b.width as usize, b.height as usize);
    let inside = |x: usize, y: usize| x.wrapping_sub(x0) < bw && y.wrapping_sub(y0) < bh;
    // Forward steps reach one row down and one column either side: the rows
    // from y0 - 1 and the columns x0 - 1 ..= x1 + 1 hold every such pair.
    let first_row = y0.saturating_sub(1);
    let cols = x0.saturating_sub(1)..(x0 + bw + 1).min(w);
    let parts = map_blocks(y0 + bh - first_row, ROW_BLOCK, |a, e| {
        let mut sum = 0.0;
        for y in first_row + a..first_row + e {
            for x in cols.clone() {
                let fi = labels[y * w + x].is_foreground();
                for (s, &(dx, dy, _)) in steps.iter().enumerate() {
                    let Some((nx, ny)) = step(x, y, (dx, dy), w, h) else {
                        continue;
                    };
                    if (inside(x, y) || inside(nx, ny)) && fi != labels[ny * w + nx].is_foreground()
                    {
                        sum += weights.of(features, x, y, s);
                    }
                }
            }
        }
        sum
    });
    parts.into_iter().sum()
}

/// Region costs of both labels, and their best components, for a palette
/// entry (as the batched scorer computes them, in f32; sums are taken in f64).
#[derive(Debug, Clone, Copy)]
struct EntryCost {
    cb: f32,
    cf: f32,
    kb: u8,
    kf: u8,
}

struct State {
    width: u32,
    height: u32,
    features: Vec<Feature>,
    labels: Vec<Label>,
    /// The distinct features: the models' work is done once per entry.
    palette: Palette,
    /// Per palette entry, its component in each side's mixture
    /// (`[background, foreground]`).
    comp: Vec<[u8; 2]>,
    /// Per palette entry, its pixels of each side outside the box of free
    /// pixels (whose labels never change).
    outside: Vec<[u32; 2]>,
    /// Boundary weights.
    weights: Weights,
    /// The box of free pixels (graph nodes); `None` when nothing is free.
    bbox: Option<Rect>,
    /// Folded t-link parts of the box's edge pixels, from hard neighbours
    /// outside the box.
    folded: Folded,
    graph: Option<GridGraph<i32>>,
    bg: Gmm,
    fg: Gmm,
    depth_fallback: Option<(f64, f64)>,
    energies: Vec<f64>,
    converged: bool,
    lambda: f64,
}

/// The t-link parts (source, sink) folded into a box's pixels from their hard
/// neighbours outside it: only the pixels on the box's edges have any, so
/// only those are stored (a large box's interior would take 16 bytes a pixel).
struct Folded {
    bw: usize,
    bh: usize,
    /// The top row, the bottom row, then the left and the right column
    /// without their corners.
    edges: Vec<(f64, f64)>,
}

impl Folded {
    fn new(bw: usize, bh: usize) -> Self {
        Self {
            bw,
            bh,
            edges: vec![(0.0, 0.0); 2 * bw + 2 * bh.saturating_sub(2)],
        }
    }

    /// The slot of box pixel `(r, c)` if it is on an edge.
    #[inline]
    fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let (bw, bh) = (self.bw, self.bh);
        if r == 0 {
            Some(c)
        } else if r + 1 == bh {
            Some(bw + c)
        } else if c == 0 {
            Some(2 * bw + r - 1)
        } else if c + 1 == bw {
            Some(2 * bw + bh - 2 + r - 1)
        } else {
            None
        }
    }
}

/// The graph of the box of free pixels, with its n-links, and the t-link
/// parts folded from hard neighbours outside the box.
struct BoxGraph {
    bbox: Rect,
    folded: Folded,
    graph: GridGraph<i32>,
}

impl BoxGraph {
    /// The graph over `bbox`, the box of free pixels of `labels` in an image
    /// of `(width, height)`, with the n-links of `weights`.
    fn new(
        weights: &Weights,
        labels: &[Label],
        (width, height): (u32, u32),
        p: &GrabCutParams,
        bbox: Rect,
    ) -> Result<Self> {
        let (w, h) = (width as usize, height as usize);
        let (x0, y0) = (bbox.x as usize, bbox.y as usize);
        let (bw, bh) = (bbox.width as usize, bbox.height as usize);
        let conn = match p.neighbourhood {
            Neighbourhood::Four => GridConnectivity::Four,
            Neighbourhood::Eight => GridConnectivity::Eight,
        };
        // The graph holds the box transposed, its rows the box's columns: a
        // large graph's solve is split in two bands of rows, here the box's
        // left and right halves. A photo's content is layered top to bottom
        // (sky, object, table or ground), so its top and bottom halves differ far
        // more in how hard they are to cut than its left and right halves,
        // around an object boxed in the middle (the cut is the same either way;
        // measured in the crate README).
        let mut g = GridGraph::<i32>::new_2d(bbox.height, bbox.width, conn)?;
        // Only the cut is used, and it is the same for every maximum flow.
        g.set_adaptive_split(true);
        let steps = forward_steps(p.neighbourhood);
        let inside = |x: usize, y: usize| x.wrapping_sub(x0) < bw && y.wrapping_sub(y0) < bh;
        // n-links: the pairs inside the box, per direction, in the graph's order.
        for (s, &(dx, dy, _)) in steps.iter().enumerate() {
            // The box lies in the image: a neighbour in the box is in the image.
            let caps = transposed_with(bw, bh, |r, c| {
                if c.wrapping_add_signed(dx as isize) < bw && r + (dy as usize) < bh {
                    to_capacity(weights.at(x0 + c, y0 + r)[s])
                } else {
                    0
                }
            });
            g.set_all_neighbor_capacities(grid_dir(dy, dx), &caps)?;
        }
        // Pairs with one pixel outside the box (where the outside pixel is hard:
        // cutting the pair costs its weight exactly when the box pixel takes the
        // other label) are folded into the box pixel's t-links. Such a pair
        // starts in the row just above the box or on its last row, or in the
        // columns on either side of its left or right edge.
        let mut folded = Folded::new(bw, bh);
        let (x_lo, x_hi) = (x0.saturating_sub(1), (x0 + bw + 1).min(w));
        let mut edge_cols: Vec<usize> = [x0.wrapping_sub(1), x0, x0 + bw - 1, x0 + bw]
            .into_iter()
            .filter(|x| (x_lo..x_hi).contains(x))
            .collect();
        edge_cols.dedup(); // ascending already: x0 - 1 <= x0 <= x0 + bw - 1 < x0 + bw
        for y in y0.saturating_sub(1)..y0 + bh {
            let full = y + 1 == y0 || y + 1 == y0 + bh;
            let cols: &mut dyn Iterator<Item = usize> = if full {
                &mut (x_lo..x_hi)
            } else {
                &mut edge_cols.iter().copied()
            };
            for x in cols {
                let wq = weights.at(x, y);
                for (s, &(dx, dy, _)) in steps.iter().enumerate() {
                    let Some((nx, ny)) = step(x, y, (dx, dy), w, h) else {
                        continue;
                    };
                    let ((bx, by), other) = match (inside(x, y), inside(nx, ny)) {
                        (true, false) => ((x, y), ny * w + nx),
                        (false, true) => ((nx, ny), y * w + x),
                        _ => continue,
                    };
                    let slot = folded.slot(by - y0, bx - x0);
                    let f =
                        &mut folded.edges[slot.expect("a pair leaving the box starts at its edge")];
                    if labels[other].is_foreground() {
                        f.1 += wq[s]; // box pixel on the sink side pays
                    } else {
                        f.0 += wq[s]; // box pixel on the source side pays
                    }
                }
            }
        }
        Ok(Self {
            bbox,
            folded,
            graph: g,
        })
    }
}

impl State {
    fn new(
        width: u32,
        height: u32,
        features: Vec<Feature>,
        labels: Vec<Label>,
        p: &GrabCutParams,
    ) -> Result<Self> {
        let (n_bg, n_fg) = labels.iter().fold((0usize, 0usize), |(b, f), l| {
            if l.is_foreground() {
                (b, f + 1)
            } else {
                (b + 1, f)
            }
        });
        if n_bg == 0 {
            return Err(Error::NoBackground);
        }
        if n_fg == 0 {
            return Err(Error::NoForeground);
        }
        let use_depth = features.iter().any(has_depth);
        let depth_fallback = use_depth.then(|| {
            let (mut s, mut ss, mut c) = (0.0f64, 0.0f64, 0.0f64);
            for f in features.iter().filter(|f| has_depth(f)) {
                let d = f64::from(f[3]);
                s += d;
                ss += d * d;
                c += 1.0;
            }
            let mean = s / c;
            // Four times the scene's depth variance: "could be anywhere".
            (mean, (4.0 * (ss / c - mean * mean)).max(1.0))
        });
        let free = free_bbox(&labels, width, height);
        let region = free.map(|b| grown_by_one(b, width, height));
        // Two chains of independent work, side by side: the palette and the
        // k-means components (mostly serial steps), and the pairwise weights
        // and the graph's n-links (which do not depend on the models).
        let ((palette, outside, comp), (weights, graph)) = crate::parallel::join(
            || {
                let palette = Palette::of(&features);
                let outside = outside_counts(&palette, &labels, width, free);
                let comp = initial_components(&palette, &labels, p);
                (palette, outside, comp)
            },
            || {
                let weights = Weights::new(&features, width, height, p, use_depth, region);
                let graph = free
                    .map(|b| BoxGraph::new(&weights, &labels, (width, height), p, b))
                    .transpose();
                (weights, graph)
            },
        );
        let (bbox, folded, graph) = match graph? {
            Some(g) => (Some(g.bbox), g.folded, Some(g.graph)),
            None => (None, Folded::new(0, 0), None),
        };
        let mut state = Self {
            width,
            height,
            features,
            labels,
            palette,
            comp,
            outside,
            weights,
            bbox,
            folded,
            graph,
            bg: Gmm::fit(&[], None, None),
            fg: Gmm::fit(&[], None, None),
            depth_fallback,
            energies: Vec::new(),
            converged: false,
            lambda: 9.0 * p.gamma,
        };
        state.init_models(p, free);
        Ok(state)
    }

    /// The models of the k-means components ([`initial_components`]), then one
    /// assignment and fit (OpenCV's first iteration before its cut), on the
    /// palette entries weighted by their pixels; `free` is the box of free
    /// pixels ([`free_bbox`] of the labels).
    fn init_models(&mut self, p: &GrabCutParams, free: Option<Rect>) {
        let k = p.components;
        let counts = self.side_counts(free);
        let (sb, sf) = self.statistics(k, &counts);
        self.bg = Gmm::fit(&sb, None, self.depth_fallback);
        self.fg = Gmm::fit(&sf, None, self.depth_fallback);
        let table = self.score_palette(&self.scorers(p.data_term));
        self.assign(&table);
        let (sb, sf) = self.statistics(k, &counts);
        self.bg = Gmm::fit(&sb, Some(&self.bg), self.depth_fallback);
        self.fg = Gmm::fit(&sf, Some(&self.fg), self.depth_fallback);
    }

    /// Both mixtures prepared for batched scoring.
    fn scorers(&self, data_term: DataTerm) -> (Scorer, Scorer) {
        (
            Scorer::new(&self.bg, data_term),
            Scorer::new(&self.fg, data_term),
        )
    }

    /// Both labels' region costs and components for every palette entry.
    fn score_palette(&self, (bg, fg): &(Scorer, Scorer)) -> Vec<EntryCost> {
        let zero = EntryCost {
            cb: 0.0,
            cf: 0.0,
            kb: 0,
            kf: 0,
        };
        let colours = &self.palette.colours;
        let mut costs = vec![zero; colours.len()];
        for_chunks_mut(&mut costs, |start, out| {
            let m = out.len();
            let (mut cb, mut cf) = (vec![0.0f32; m], vec![0.0f32; m]);
            let (mut kb, mut kf) = (vec![0u8; m], vec![0u8; m]);
            let f = &colours[start..start + m];
            bg.score(f, &mut cb, &mut kb);
            fg.score(f, &mut cf, &mut kf);
            for (j, c) in out.iter_mut().enumerate() {
                *c = EntryCost {
                    cb: cb[j],
                    cf: cf[j],
                    kb: kb[j],
                    kf: kf[j],
                };
            }
        });
        costs
    }

    /// Every entry's component in each side's mixture: the best under the
    /// models that scored `table`.
    fn assign(&mut self, table: &[EntryCost]) {
        for (c, t) in self.comp.iter_mut().zip(table) {
            *c = [t.kb, t.kf];
        }
    }

    /// The region costs of the pixels outside the box of free pixels, under
    /// the models that scored `table` (chunk sums added in order).
    fn outside_cost(&self, table: &[EntryCost]) -> f64 {
        let parts = map_chunks(table.len(), |a, b| {
            (a..b)
                .map(|e| {
                    let ([nb, nf], t) = (self.outside[e], table[e]);
                    f64::from(nb) * f64::from(t.cb) + f64::from(nf) * f64::from(t.cf)
                })
                .sum::<f64>()
        });
        parts.into_iter().sum()
    }

    /// Pixels per palette entry and side (`[background, foreground]`): those
    /// outside the box of free pixels, and those of box `b` under the
    /// current labels.
    fn side_counts(&self, b: Option<Rect>) -> Vec<[u32; 2]> {
        let mut counts = self.outside.clone();
        if let Some(b) = b {
            let w = self.width as usize;
            for y in b.y as usize..(b.y + b.height) as usize {
                let row = y * w + b.x as usize..y * w + (b.x + b.width) as usize;
                count_sides(
                    &mut counts,
                    &self.palette.index[row.clone()],
                    &self.labels[row],
                );
            }
        }
        counts
    }

    /// Sufficient statistics per (side, component) of the pixels counted in
    /// `counts` (see [`State::side_counts`]), entry by entry, summed chunk by
    /// chunk in order.
    fn statistics(&self, k: usize, counts: &[[u32; 2]]) -> (Vec<Stats>, Vec<Stats>) {
        let colours = &self.palette.colours;
        let parts = map_chunks(counts.len(), |a, b| {
            let mut sides = [vec![Stats::default(); k], vec![Stats::default(); k]];
            for e in a..b {
                for (s, side) in sides.iter_mut().enumerate() {
                    if counts[e][s] > 0 {
                        let j = usize::from(self.comp[e][s]).min(k - 1);
                        side[j].add_weighted(&colours[e], f64::from(counts[e][s]));
                    }
                }
            }
            sides
        });
        let mut sb = vec![Stats::default(); k];
        let mut sf = vec![Stats::default(); k];
        for [pb, pf] in parts {
            for j in 0..k {
                sb[j].merge(&pb[j]);
                sf[j].merge(&pf[j]);
            }
        }
        (sb, sf)
    }

    fn run(&mut self, p: &GrabCutParams) -> Result<()> {
        let k = p.components;
        let Some(bbox) = self.bbox else {
            self.converged = true;
            return Ok(());
        };
        let (bw, bh, width) = (
            bbox.width as usize,
            bbox.height as usize,
            self.width as usize,
        );
        let row_of = |r: usize| box_to_image(bbox, width, r * bw);
        // The box's rows, as ranges of box pixels and of image pixels.
        let rows = move || {
            (0..bbox.height as usize)
                .map(move |r| (r * bw..(r + 1) * bw, row_of(r)..row_of(r) + bw))
        };
        // The boundary energy of the labels: set beside the first cut, then
        // changed by each cut's flips.
        let mut boundary = 0.0;
        let mut last: Option<(f64, Gmm, Gmm)> = None;
        // Foreground labels outside the box (hard: they never change).
        let fg_outside: usize = self.outside.iter().map(|c| c[1] as usize).sum();
        for _ in 0..p.max_iterations {
            // 1. Region costs of both labels (and their components) for every
            //    palette entry under the current models; the box's pixels and
            //    the fixed others read theirs from it.
            let scorers = self.scorers(p.data_term);
            let table = self.score_palette(&scorers);
            let index = &self.palette.index;
            // Pixel i's region cost on a side.
            let cost = |i: usize, fg: bool| {
                let c = table[index[i] as usize];
                f64::from(if fg { c.cf } else { c.cb })
            };
            // The box's region costs: row sums in parallel, added in row order
            // (the bits of a serial sum).
            let labels = &self.labels;
            let row_sums = map_blocks(bh, ROW_BLOCK, |a, e| {
                rows()
                    .skip(a)
                    .take(e - a)
                    .map(|(_, i)| i.map(|i| cost(i, labels[i].is_foreground())).sum::<f64>())
                    .collect::<Vec<f64>>()
            });
            let unary_before = row_sums.iter().flatten().sum::<f64>();
            let outside = self.outside_cost(&table);
            // 2. t-links and the cut, re-solved from the previous flow and trees.
            let graph = self.graph.as_mut().expect("a box has a graph");
            let (labels, folded, lambda) = (&self.labels, &self.folded, self.lambda);
            // A free pixel's t-links (source, sink), before the folded parts.
            let free_tlinks = |cost: EntryCost| {
                let (cb, cf) = (f64::from(cost.cb), f64::from(cost.cf));
                let (cb, cf) = (cb.min(cf + TLINK_CLAMP), cf.min(cb + TLINK_CLAMP));
                let m = cb.min(cf);
                // Source side = foreground: cutting source -> p (p in the
                // background) costs D_bg, p -> sink D_fg.
                if m.is_finite() {
                    (cb - m, cf - m)
                } else {
                    (0.0, 0.0)
                }
            };
            // Those of a free pixel away from the box's edges (nothing folded)
            // depend on its palette entry alone: once per entry.
            let entry_tlinks: Vec<(i32, i32)> = map_chunks(table.len(), |a, b| {
                table[a..b]
                    .iter()
                    .map(|&cost| {
                        let (src, snk) = free_tlinks(cost);
                        (to_capacity(src), to_capacity(snk))
                    })
                    .collect::<Vec<_>>()
            })
            .concat();
            // In the graph's node order; freed before the cut.
            let tlinks = transposed_with(bw, bh, |r, c| {
                let label = labels[row_of(r) + c];
                let slot = folded.slot(r, c);
                if label.is_free() && slot.is_none() {
                    return entry_tlinks[index[row_of(r) + c] as usize];
                }
                let (fs, ft) = slot.map_or((0.0, 0.0), |s| folded.edges[s]);
                let (src, snk) = match label {
                    Label::Background => (0.0, lambda),
                    Label::Foreground => (lambda, 0.0),
                    _ => free_tlinks(table[index[row_of(r) + c] as usize]),
                };
                (to_capacity(src + ft), to_capacity(snk + fs))
            });
            graph.set_all_terminal_capacities(&tlinks)?;
            drop(tlinks);
            // The boundary energy of the initial labels, beside the first cut
            // (the cut's second core is often idle); after each cut it changes
            // by `energy_change`.
            let (features, weights, height) = (&self.features, &self.weights, self.height as usize);
            let first = self.energies.is_empty();
            let (solved, initial) = crate::parallel::join(
                || graph.maxflow(),
                || {
                    first.then(|| {
                        let whole = Rect::new(0, 0, width as u32, height as u32);
                        let steps = forward_steps(p.neighbourhood);
                        boundary_in_box(labels, weights, features, (width, height), steps, whole)
                    })
                },
            );
            if let Some(initial) = initial {
                boundary = initial;
            }
            let e_before = outside + unary_before + boundary;
            if let Some((e_last, bg, fg)) = &last
                && e_before > *e_last
            {
                // The refit raised the energy (possible with mixture costs): undo
                // it and stop (the cut is not used).
                self.bg = bg.clone();
                self.fg = fg.clone();
                self.converged = true;
                return Ok(());
            }
            solved?;
            // Only the box's rows change.
            let box_rows = bbox.y as usize * width..(bbox.y + bbox.height) as usize * width;
            let before = self.labels[box_rows.clone()].to_vec();
            let (flipped, fg_in_box) =
                labels_from_cut(&mut self.labels[box_rows.clone()], width, bbox, graph);
            let (d_unary, d_boundary) = energy_change(
                &self.labels,
                (&before, box_rows.start),
                &flipped,
                cost,
                &self.weights,
                &self.features,
                (width, height),
                forward_steps(p.neighbourhood),
            );
            let boundary_before = boundary;
            boundary += d_boundary;
            let mut changed = !flipped.is_empty();
            let mut e = outside + (unary_before + d_unary) + boundary;
            if e > e_before {
                // The integer cut missed the exact optimum: keep the old labels.
                self.labels[box_rows].copy_from_slice(&before);
                (e, boundary, changed) = (e_before, boundary_before, false);
            }
            self.energies.push(e);
            let n_fg = fg_outside + fg_in_box;
            let unchanged = !changed;
            let stalled = last
                .as_ref()
                .is_some_and(|(e_last, _, _)| e_last - e <= p.tolerance * e_last.abs());
            if unchanged || stalled || n_fg == 0 {
                // Converged (or nothing left to model as foreground).
                self.converged = true;
                return Ok(());
            }
            // 3. Assignment (the components found above with these same
            //    models) and refit.
            self.assign(&table);
            let counts = self.side_counts(Some(bbox));
            let (sb, sf) = self.statistics(k, &counts);
            let keep = p.data_term == DataTerm::BestComponent;
            let (bg, fg) = (
                Gmm::fit(&sb, keep.then_some(&self.bg), self.depth_fallback),
                Gmm::fit(&sf, keep.then_some(&self.fg), self.depth_fallback),
            );
            last = Some((
                e,
                std::mem::replace(&mut self.bg, bg),
                std::mem::replace(&mut self.fg, fg),
            ));
        }
        Ok(())
    }

    fn finish(self) -> Segmentation {
        Segmentation {
            width: self.width,
            height: self.height,
            labels: self.labels,
            energies: self.energies,
            converged: self.converged,
            background: self.bg,
            foreground: self.fg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use image::RgbImage;

    /// The first cut minimises the GrabCut energy under the models it is made
    /// with: its energy is the least over every labelling of the box, found by
    /// trying them all, to within the rounding of the integer capacities. This
    /// checks the graph as built: n-links in every direction of the (transposed)
    /// grid, the neighbours outside the box folded into t-links, and the t-links.
    #[test]
    fn first_cut_minimises_the_energy_over_every_labelling() {
        let mut rng = SplitMix64::new(0x9e37_79b9_7f4a_7c15);
        let configs = [
            (5u32, 3u32, Neighbourhood::Eight),
            (3, 5, Neighbourhood::Eight),
            (4, 4, Neighbourhood::Four),
        ];
        for (bw, bh, neighbourhood) in configs {
            for instance in 0..6 {
                let (w, h) = (bw + 4, bh + 2);
                let b = Rect::new(2, 1, bw, bh);
                let in_box =
                    |x: u32, y: u32| (b.x..b.x + bw).contains(&x) && (b.y..b.y + bh).contains(&y);
                // A stroke of sure foreground just left of the box; the rest of
                // the outside sure background; the box free.
                let stroke = |x: u32, y: u32| x == b.x - 1 && (b.y..b.y + bh).contains(&y);
                let mask = GrayImage::from_fn(w, h, |x, y| {
                    Luma([if in_box(x, y) {
                        3
                    } else {
                        u8::from(stroke(x, y))
                    }])
                });
                // Two close colours with noise (the stroke's more often in the
                // box): weak t-links, so that the n-links decide.
                let img =
                    RgbImage::from_fn(w, h, |x, y| {
                        let share = if stroke(x, y) {
                            10
                        } else if in_box(x, y) {
                            6
                        } else {
                            1
                        };
                        let base = if rng.next_u64() % 10 < share {
                            [130, 100, 100]
                        } else {
                            [100, 100, 130]
                        };
                        image::Rgb(base.map(|c: i32| {
                            (c + (rng.next_u64() % 61) as i32 - 30).clamp(0, 255) as u8
                        }))
                    });
                let mut p = GrabCutParams::default().with_max_iterations(1);
                p.neighbourhood = neighbourhood;
                p.seed = instance;
                let labels = initial_labels(Init::Mask(&mask), w, h).unwrap();
                let feats = features(&img, None::<Depth<'_, Vec<u16>>>, &p, &labels).unwrap();
                let mut st = State::new(w, h, feats, labels, &p).unwrap();
                let table = st.score_palette(&st.scorers(p.data_term));
                let costs: Vec<EntryCost> = (0..(bw * bh) as usize)
                    .map(|q| table[st.palette.index[box_to_image(b, w as usize, q)] as usize])
                    .collect();
                let outside = st.outside_cost(&table);
                let steps = forward_steps(neighbourhood);
                let whole = Rect::new(0, 0, w, h);
                let dims = (w as usize, h as usize);
                let n = (bw * bh) as usize;
                let mut trial = st.labels.clone();
                let mut least = f64::INFINITY;
                for set in 0..1u32 << n {
                    let mut unary = 0.0;
                    for q in 0..n {
                        let fg = set >> q & 1 == 1;
                        trial[box_to_image(b, w as usize, q)] = if fg {
                            Label::ProbablyForeground
                        } else {
                            Label::ProbablyBackground
                        };
                        unary += f64::from(if fg { costs[q].cf } else { costs[q].cb });
                    }
                    let boundary =
                        boundary_in_box(&trial, &st.weights, &st.features, dims, steps, whole);
                    least = least.min(outside + unary + boundary);
                }
                st.run(&p).unwrap();
                let e = st.energies[0];
                // Every capacity is rounded by at most half a unit.
                let slack = (n * (steps.len() * 2 + 2)) as f64 * 0.5 / CAPACITY_SCALE;
                assert!(
                    e <= least + slack && e >= least - 1e-9,
                    "{bw}x{bh} {neighbourhood:?} #{instance}: cut energy {e}, least {least}"
                );
            }
        }
    }

    /// The energy change of a set of flips, counted over the flipped pixels'
    /// pairs, is the difference of the energies computed in full, for flips
    /// next to one another, at the box's edges and at the image's.
    #[test]
    fn energy_change_matches_the_energies_in_full() {
        let mut rng = SplitMix64::new(0x5eed);
        for neighbourhood in [Neighbourhood::Four, Neighbourhood::Eight] {
            for instance in 0..8u64 {
                let (w, h) = (9u32, 7u32);
                // The box reaches the image's right and bottom edges.
                let b = Rect::new(2, 1, 7, 6);
                let img = RgbImage::from_fn(w, h, |_, _| {
                    image::Rgb([0, 1, 2].map(|_| (rng.next_u64() % 256) as u8))
                });
                let p = GrabCutParams {
                    neighbourhood,
                    seed: instance,
                    ..GrabCutParams::default()
                };
                let labels = initial_labels(Init::Rect(b), w, h).unwrap();
                let feats = features(&img, None::<Depth<'_, Vec<u16>>>, &p, &labels).unwrap();
                let mut st = State::new(w, h, feats, labels, &p).unwrap();
                let table = st.score_palette(&st.scorers(p.data_term));
                let index = &st.palette.index;
                let cost = |i: usize, fg: bool| {
                    let c = table[index[i] as usize];
                    f64::from(if fg { c.cf } else { c.cb })
                };
                let dims = (w as usize, h as usize);
                let steps = forward_steps(neighbourhood);
                let whole = Rect::new(0, 0, w, h);
                let energy = |labels: &[Label]| {
                    let unary: f64 = (0..labels.len())
                        .map(|i| cost(i, labels[i].is_foreground()))
                        .sum();
                    let boundary =
                        boundary_in_box(labels, &st.weights, &st.features, dims, steps, whole);
                    (unary, boundary)
                };
                // Random box labels, then a random set of them flipped.
                for i in 0..st.labels.len() {
                    if st.labels[i].is_free() && rng.next_u64().is_multiple_of(2) {
                        st.labels[i] = Label::ProbablyBackground;
                    }
                }
                let before = st.labels.clone();
                let mut flipped = Vec::new();
                for i in 0..st.labels.len() {
                    if st.labels[i].is_free() && rng.next_u64().is_multiple_of(3) {
                        st.labels[i] = if st.labels[i].is_foreground() {
                            Label::ProbablyBackground
                        } else {
                            Label::ProbablyForeground
                        };
                        flipped.push(i as u32);
                    }
                }
                // `before` as the labels of the box's rows only.
                let off = b.y as usize * w as usize;
                let (d_unary, d_boundary) = energy_change(
                    &st.labels,
                    (&before[off..], off),
                    &flipped,
                    cost,
                    &st.weights,
                    &st.features,
                    dims,
                    steps,
                );
                let ((u0, b0), (u1, b1)) = (energy(&before), energy(&st.labels));
                assert!((u1 - u0 - d_unary).abs() < 1e-9 * u0.abs().max(1.0));
                assert!(
                    (b1 - b0 - d_boundary).abs() < 1e-9 * b0.abs().max(1.0),
                    "{neighbourhood:?} #{instance}: {} vs {d_boundary}",
                    b1 - b0
                );
                assert!(d_boundary != 0.0, "the flips change the boundary");
                st.labels = before;
            }
        }
    }
}
