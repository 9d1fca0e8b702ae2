//! `grasp locate`: one frame, or a dataset manifest in parallel.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use grasp::{Camera, LocateParams, Located, locate};
use rayon::prelude::*;
use serde_json::{Value, json};

use crate::cli_error::CliError;
use crate::io::{BoxArg, parse_box, read_depth16, read_rgb};

/// Arguments of `grasp locate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Colour image (PNG or JPEG).
    #[arg(long, required_unless_present = "batch")]
    color: Option<PathBuf>,
    /// Registered 16-bit depth PNG (0 = no reading).
    #[arg(long, required_unless_present = "batch")]
    depth: Option<PathBuf>,
    /// camera.json (`../shared/DESIGN.md`).
    #[arg(long, required_unless_present = "batch")]
    camera: Option<PathBuf>,
    /// The operator's box X,Y,W,H in pixels.
    // A value starting with `-` goes to the box parser (see `segment`).
    #[arg(
        long = "box",
        value_name = "X,Y,W,H",
        value_parser = parse_box,
        required_unless_present = "batch",
        allow_hyphen_values = true
    )]
    rect: Option<BoxArg>,
    /// Write the paper's Fig. 11 panels for this frame.
    #[arg(long)]
    viz: Option<PathBuf>,
    /// Also write the result to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// MANIFEST.csv with columns name,color,depth,camera,x,y,w,h (paths relative
    /// to the manifest); one DIR/<name>.json per row.
    #[arg(long, conflicts_with_all = ["color", "depth", "camera", "rect", "viz", "json"], requires = "out")]
    batch: Option<PathBuf>,
    /// Output folder of --batch.
    #[arg(long)]
    out: Option<PathBuf>,
    /// I/N: take the rows whose index mod N is I.
    #[arg(long, requires = "batch")]
    shard: Option<String>,
}

fn bad(m: impl Into<String>) -> CliError {
    CliError::usage(m)
}

/// Reads camera.json; the flag says whether it gives `base_from_camera` (if
/// not, the base frame is the camera's and "up" is unknown).
pub(crate) fn read_camera(path: &Path) -> Result<(Camera, bool), CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(format!("cannot read camera {}: {e}", path.display())))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("camera {}: not JSON: {e}", path.display())))?;
    let cam = Camera::from_json(&v).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let mounted = v.get("base_from_camera").is_some_and(|t| !t.is_null());
    Ok((cam, mounted))
}

/// The output keys of DESIGN.md plus `yaw_rad` and a few more.
pub(crate) fn result_json(f: &Located) -> Value {
    let g = &f.geometry;
    json!({
        "pixel": [f.pixel.x, f.pixel.y],
        "camera_xyz": f.camera_xyz.coords.as_slice(),
        "base_xyz": f.base_xyz.coords.as_slice(),
        "height_m": g.height,
        "yaw_rad": g.yaw,
        "footprint_half_m": [g.footprint.0, g.footprint.1],
        "support_fitted": g.support_fitted,
        "mask_pixels": f.mask_pixels,
        "threshold": f.threshold,
        "plain_base_xyz": f.plain_base_xyz.map(|p| p.coords.as_slice().to_vec()),
        "seconds": {"filter": f.times.filter, "grabcut": f.times.grabcut, "binarize": f.times.binarize, "geometry": f.times.geometry},
    })
}

/// Locates one frame from files.
fn one(
    color: &Path,
    depth: &Path,
    camera: &Path,
    rect: grasp::grabcut::Rect,
) -> Result<(Located, grasp::image::RgbImage, Camera), CliError> {
    let rgb = read_rgb(color)?;
    let d = read_depth16(depth)?;
    let (cam, mounted) = read_camera(camera)?;
    let mut params = LocateParams::default();
    if !mounted {
        params.geometry.up = None;
    }
    let found = locate(&rgb, &d, &cam, rect, &params).map_err(|e| bad(e.to_string()))?;
    Ok((found, rgb, cam))
}

/// Runs `grasp locate`.
pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    if let Some(manifest) = &args.batch {
        return batch(
            manifest,
            args.out.as_deref().unwrap_or(Path::new(".")),
            args.shard.as_deref(),
        );
    }
    let (Some(color), Some(depth), Some(camera), Some(BoxArg(rect))) =
        (&args.color, &args.depth, &args.camera, args.rect)
    else {
        return Err(bad(
            "--color, --depth, --camera and --box are needed (or --batch)",
        ));
    };
    let (found, rgb, cam) = one(color, depth, camera, rect)?;
    let out = result_json(&found);
    if let Some(path) = &args.viz {
        let px = cam.project(&found.camera_xyz).map(|p| (p.x, p.y));
        crate::viz::fig11(&rgb, &found, rect, px)
            .save(path)
            .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))?;
    }
    let line = serde_json::to_string(&out).unwrap_or_default();
    if let Some(path) = &args.json {
        std::fs::write(path, line.clone() + "\n")
            .map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))?;
    }
    println!("{line}");
    Ok(())
}

/// One manifest row.
#[derive(Debug, Clone)]
struct Row {
    name: String,
    color: PathBuf,
    depth: PathBuf,
    camera: PathBuf,
    rect: grasp::grabcut::Rect,
}

fn read_manifest(path: &Path) -> Result<Vec<Row>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(format!("cannot read manifest {}: {e}", path.display())))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let want = ["name", "color", "depth", "camera", "x", "y", "w", "h"];
    let col: Vec<usize> = want
        .iter()
        .map(|k| {
            header.iter().position(|h| h == k).ok_or_else(|| {
                bad(format!(
                    "manifest {}: no column {k:?} (need {})",
                    path.display(),
                    want.join(",")
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        let get = |k: usize| {
            f.get(col[k]).copied().ok_or_else(|| {
                bad(format!(
                    "manifest {} row {}: too few columns",
                    path.display(),
                    i + 1
                ))
            })
        };
        let num = |k: usize| -> Result<u32, CliError> {
            get(k)?.parse().map_err(|_| {
                bad(format!(
                    "manifest {} row {}: {} is not a non-negative integer",
                    path.display(),
                    i + 1,
                    want[k]
                ))
            })
        };
        let name = get(0)?.to_owned();
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
            return Err(bad(format!(
                "manifest {} row {}: bad name {name:?}",
                path.display(),
                i + 1
            )));
        }
        rows.push(Row {
            name,
            color: dir.join(get(1)?),
            depth: dir.join(get(2)?),
            camera: dir.join(get(3)?),
            rect: grasp::grabcut::Rect::new(num(4)?, num(5)?, num(6)?, num(7)?),
        });
    }
    Ok(rows)
}

fn parse_shard(s: &str) -> Result<(usize, usize), CliError> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| bad(format!("--shard {s:?}: expected I/N")))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| bad(format!("--shard {s:?}: I is not an integer")))?,
        n.trim()
            .parse()
            .map_err(|_| bad(format!("--shard {s:?}: N is not an integer")))?,
    );
    if n == 0 || i >= n {
        return Err(bad(format!("--shard {s:?}: need 0 <= I < N")));
    }
    Ok((i, n))
}

/// Every row of the shard in parallel; a failed frame's JSON holds its error.
fn batch(manifest: &Path, out: &Path, shard: Option<&str>) -> Result<(), CliError> {
    let (si, sn) = shard.map_or(Ok((0, 1)), parse_shard)?;
    let rows: Vec<Row> = read_manifest(manifest)?
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % sn == si)
        .map(|(_, r)| r)
        .collect();
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::failure(format!("cannot create {}: {e}", out.display())))?;
    let done = AtomicUsize::new(0);
    let total = rows.len();
    let results: Vec<Result<(), String>> = rows
        .par_iter()
        .map(|r| {
            let v = match one(&r.color, &r.depth, &r.camera, r.rect) {
                Ok((found, _, _)) => {
                    let mut v = result_json(&found);
                    v["name"] = json!(r.name);
                    v
                }
                Err(e) => json!({"name": r.name, "error": e.message()}),
            };
            let path = out.join(format!("{}.json", r.name));
            let res = std::fs::write(&path, serde_json::to_string(&v).unwrap_or_default() + "\n")
                .map_err(|e| format!("cannot write {}: {e}", path.display()));
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r[{k}/{total}] {}", r.name);
            let _ = err.flush();
            if v.get("error").is_some() {
                Err(r.name.clone())
            } else {
                res
            }
        })
        .collect();
    if total > 0 {
        eprintln!();
    }
    let failed: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    println!(
        "{}",
        json!({"frames": total, "ok": total - failed.len(), "failed": failed})
    );
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::failure(format!(
            "{} of {total} frames failed (their JSON files say why)",
            failed.len()
        )))
    }
}
