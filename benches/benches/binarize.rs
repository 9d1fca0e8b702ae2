//! The binarisation chain of the paper's section II.B: grey-scale, histogram,
//! iterative threshold, moments of the foreground, on 640x480 and 1920x1080.
//! Compare with `benches/peers/binarize_opencv.py` (OpenCV's cvtColor +
//! threshold + moments on the same synthetic images) in the same session.

use std::hint::black_box;

use binarize::{Histogram, Moments, iterative_level, to_gray};
use boxgrasp_benches::segmented_scene;
use criterion::{Criterion, criterion_group, criterion_main};

fn chain(c: &mut Criterion) {
    let mut group = c.benchmark_group("binarize_chain");
    for (w, h) in [(640u32, 480u32), (1920, 1080)] {
        let img = segmented_scene(w, h, 7);
        group.bench_function(format!("{w}x{h}"), |b| {
            b.iter(|| {
                let grey = to_gray(black_box(&img));
                let t = iterative_level(&Histogram::from_image(&grey)).expect("non-empty image");
                let m = Moments::from_gray_above(&grey, t.level);
                black_box(m.centroid())
            });
        });
        let grey = to_gray(&img);
        group.bench_function(format!("gray_{w}x{h}"), |b| {
            b.iter(|| to_gray(black_box(&img)))
        });
        group.bench_function(format!("histogram_{w}x{h}"), |b| {
            b.iter(|| Histogram::from_image(black_box(&grey)))
        });
        group.bench_function(format!("moments_{w}x{h}"), |b| {
            b.iter(|| Moments::from_gray_above(black_box(&grey), 100))
        });
    }
    group.finish();
}

criterion_group!(benches, chain);
criterion_main!(benches);
