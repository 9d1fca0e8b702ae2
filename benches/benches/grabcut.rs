//! GrabCut and its parts: k-means, GMM fit, one iteration, the whole
//! segmentation at 640x480 and 1280x960, and the bilateral filter (OpenCV:
//! 5.2-5.4 ms for d = 9 at 640x480, `../shared/notes/grabcut.md`).

use std::hint::black_box;

use boxgrasp_benches::{XorShift, grabcut_scene};
use criterion::{Criterion, criterion_group, criterion_main};
use grabcut::kmeans::{KMeansParams, kmeans};
use grabcut::{Gmm, GrabCutParams, Init, Rect, bilateral_filter, grabcut};

fn parts(c: &mut Criterion) {
    let mut rng = XorShift::new(11);
    let points: Vec<[f32; 4]> = (0..100_000)
        .map(|_| {
            let r = rng.next_u64();
            [
                (r & 255) as f32,
                ((r >> 8) & 255) as f32,
                ((r >> 16) & 255) as f32,
                f32::NAN,
            ]
        })
        .collect();
    let mut g = c.benchmark_group("grabcut_parts");
    g.sample_size(10);
    g.bench_function("kmeans_100k_k5", |b| {
        b.iter(|| kmeans(black_box(&points), &KMeansParams::default()))
    });
    let labels = kmeans(&points, &KMeansParams::default());
    g.bench_function("gmm_fit_100k_k5", |b| {
        b.iter(|| Gmm::from_samples(black_box(&points), &labels, 5))
    });
    let (img, _) = grabcut_scene(640, 480, 3);
    g.bench_function("bilateral_d9_640x480", |b| {
        b.iter(|| bilateral_filter(black_box(&img), 9, 75.0, 75.0))
    });
    g.finish();
}

fn segmentation(c: &mut Criterion) {
    let mut g = c.benchmark_group("grabcut");
    g.sample_size(10);
    for (w, h) in [(640u32, 480u32), (1280, 960)] {
        let (img, (x, y, bw, bh)) = grabcut_scene(w, h, 5);
        let init = Init::Rect(Rect::new(x, y, bw, bh));
        let one = GrabCutParams::default().with_max_iterations(1);
        g.bench_function(format!("one_iteration_{w}x{h}"), |b| {
            b.iter(|| grabcut::<Vec<u8>, Vec<u16>>(black_box(&img), None, init, &one))
        });
        let five = GrabCutParams::default().with_max_iterations(5);
        g.bench_function(format!("five_iterations_{w}x{h}"), |b| {
            b.iter(|| grabcut::<Vec<u8>, Vec<u16>>(black_box(&img), None, init, &five))
        });
    }
    g.finish();
}

criterion_group!(benches, parts, segmentation);
criterion_main!(benches);
