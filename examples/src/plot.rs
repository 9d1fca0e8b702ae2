//! A small line-plot rasteriser for the command line's figures (the paper's
//! Fig. 13): panels of polylines with axes, ticks and labels in a built-in 3x5
//! pixel font, drawn into an `image::RgbImage`. Written here rather than pulling
//! a plotting stack (and a system font library) into the build.

use image::{Rgb, RgbImage};

/// Distinct colours for up to eight series.
pub(crate) const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

/// One curve.
#[derive(Debug, Clone)]
pub(crate) struct Series {
    pub(crate) label: String,
    pub(crate) points: Vec<(f64, f64)>,
    pub(crate) colour: [u8; 3],
}

/// One panel: a title, axis labels, curves and vertical marker lines.
#[derive(Debug, Clone, Default)]
pub(crate) struct Panel {
    pub(crate) title: String,
    pub(crate) x_label: String,
    pub(crate) y_label: String,
    pub(crate) series: Vec<Series>,
    /// x positions of thin grey vertical lines (segment boundaries).
    pub(crate) markers: Vec<f64>,
    /// Same scale on both axes (for paths in space).
    pub(crate) equal_axes: bool,
}

const SCALE: u32 = 2;
const GLYPH_W: u32 = 4 * SCALE;

/// 3x5 glyphs, rows top to bottom, 3 bits each (4 = left column).
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 3, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        ',' => [0, 0, 0, 2, 4],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '/' => [1, 1, 2, 4, 4],
        ':' => [0, 2, 0, 2, 0],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '=' => [0, 7, 0, 7, 0],
        '_' => [0, 0, 0, 0, 7],
        _ => [0, 0, 0, 0, 0],
    }
}

/// Draws `text` with its top-left corner at `(x, y)`.
pub(crate) fn text(img: &mut RgbImage, x: i64, y: i64, s: &str, colour: [u8; 3]) {
    for (i, c) in s.chars().enumerate() {
        let rows = glyph(c);
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for dy in 0..SCALE {
                        for dx in 0..SCALE {
                            let px =
                                x + i as i64 * i64::from(GLYPH_W) + i64::from(col * SCALE + dx);
                            let py = y + (r as i64) * i64::from(SCALE) + i64::from(dy);
                            put(img, px, py, colour);
                        }
                    }
                }
            }
        }
    }
}

fn text_width(s: &str) -> i64 {
    s.chars().count() as i64 * i64::from(GLYPH_W)
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

/// A line from `(x0, y0)` to `(x1, y1)`, `width` pixels thick (DDA).
pub(crate) fn line(
    img: &mut RgbImage,
    (x0, y0): (f64, f64),
    (x1, y1): (f64, f64),
    c: [u8; 3],
    width: i64,
) {
    let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as usize;
    for i in 0..=n {
        let u = i as f64 / n as f64;
        let (x, y) = (x0 + u * (x1 - x0), y0 + u * (y1 - y0));
        for d in 0..width {
            put(img, x.round() as i64 + d - width / 2, y.round() as i64, c);
            put(img, x.round() as i64, y.round() as i64 + d - width / 2, c);
        }
    }
}

/// About five round tick values covering `[lo, hi]`.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-9 * span {
        out.push(if v.abs() < 1e-12 * step { 0.0 } else { v });
        v += step;
    }
    out
}

fn tick_label(v: f64, step: f64) -> String {
    let digits = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    format!("{v:.digits$}")
}

/// Renders the panels stacked vertically, `width` x `panel_height` each.
pub(crate) fn render(panels: &[Panel], width: u32, panel_height: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(
        width,
        panel_height * panels.len() as u32,
        Rgb([255, 255, 255]),
    );
    for (k, p) in panels.iter().enumerate() {
        draw_panel(&mut img, p, 0, k as u32 * panel_height, width, panel_height);
    }
    img
}

fn draw_panel(img: &mut RgbImage, p: &Panel, ox: u32, oy: u32, w: u32, h: u32) {
    let (left, right, top, bottom) = (90i64, 150i64, 30i64, 40i64);
    let (x0, y0) = (i64::from(ox) + left, i64::from(oy) + top);
    let (pw, ph) = (i64::from(w) - left - right, i64::from(h) - top - bottom);
    let pts = p.series.iter().flat_map(|s| s.points.iter());
    let (mut xl, mut xh, mut yl, mut yh) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        xl = xl.min(x);
        xh = xh.max(x);
        yl = yl.min(y);
        yh = yh.max(y);
    }
    if !xl.is_finite() {
        return;
    }
    let pad = |lo: &mut f64, hi: &mut f64| {
        let s = (*hi - *lo).max(1e-9);
        *lo -= 0.05 * s;
        *hi += 0.05 * s;
    };
    pad(&mut xl, &mut xh);
    pad(&mut yl, &mut yh);
    if p.equal_axes {
        // Same metres per pixel on both axes.
        let per_px = ((xh - xl) / pw as f64).max((yh - yl) / ph as f64);
        let (cx, cy) = (0.5 * (xl + xh), 0.5 * (yl + yh));
        xl = cx - 0.5 * per_px * pw as f64;
        xh = cx + 0.5 * per_px * pw as f64;
        yl = cy - 0.5 * per_px * ph as f64;
        yh = cy + 0.5 * per_px * ph as f64;
    }
    let sx = |x: f64| x0 as f64 + (x - xl) / (xh - xl) * pw as f64;
    let sy = |y: f64| (y0 + ph) as f64 - (y - yl) / (yh - yl) * ph as f64;
    let black = [0, 0, 0];
    let grey = [200, 200, 200];
    for &m in &p.markers {
        line(img, (sx(m), y0 as f64), (sx(m), (y0 + ph) as f64), grey, 1);
    }
    let xt = ticks(xl, xh);
    let yt = ticks(yl, yh);
    let step = |t: &[f64]| if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    for &t in &xt {
        let x = sx(t);
        line(
            img,
            (x, (y0 + ph) as f64),
            (x, (y0 + ph + 4) as f64),
            black,
            1,
        );
        let l = tick_label(t, step(&xt));
        text(img, x as i64 - text_width(&l) / 2, y0 + ph + 8, &l, black);
    }
    for &t in &yt {
        let y = sy(t);
        line(img, ((x0 - 4) as f64, y), (x0 as f64, y), black, 1);
        let l = tick_label(t, step(&yt));
        text(img, x0 - 8 - text_width(&l), y as i64 - 5, &l, black);
    }
    // Frame.
    let (a, b) = ((x0 as f64, y0 as f64), ((x0 + pw) as f64, (y0 + ph) as f64));
    line(img, a, (b.0, a.1), black, 1);
    line(img, (b.0, a.1), b, black, 1);
    line(img, b, (a.0, b.1), black, 1);
    line(img, (a.0, b.1), a, black, 1);
    text(img, x0, i64::from(oy) + 8, &p.title, black);
    text(
        img,
        x0 + pw - text_width(&p.x_label),
        y0 + ph + 24,
        &p.x_label,
        black,
    );
    text(
        img,
        i64::from(ox) + 4,
        i64::from(oy) + 8 + 14,
        &p.y_label,
        black,
    );
    for (k, s) in p.series.iter().enumerate() {
        for w in s.points.windows(2) {
            line(
                img,
                (sx(w[0].0), sy(w[0].1)),
                (sx(w[1].0), sy(w[1].1)),
                s.colour,
                2,
            );
        }
        // Legend.
        let ly = y0 + 6 + 16 * k as i64;
        let lx = x0 + pw + 12;
        line(
            img,
            (lx as f64, (ly + 5) as f64),
            ((lx + 16) as f64, (ly + 5) as f64),
            s.colour,
            3,
        );
        text(img, lx + 22, ly, &s.label, black);
    }
}
