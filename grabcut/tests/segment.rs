//! GrabCut: exactness on easy images, monotone energy, determinism, RGB-D, and
//! typed errors for bad input.

use grabcut::{DataTerm, Depth, Error, GrabCutParams, Init, Label, Rect, grabcut};
use image::{GrayImage, ImageBuffer, Luma, Rgb, RgbImage};

type DepthImage = ImageBuffer<Luma<u16>, Vec<u16>>;

/// A deterministic noisy scene: an ellipse of one colour mix on a background of
/// another, with optional depth (object 10 cm in front of the table).
fn scene(
    w: u32,
    h: u32,
    seed: u64,
    fg: [f32; 3],
    bg: [f32; 3],
    noise: f32,
) -> (RgbImage, DepthImage, GrayImage) {
    let mut s = seed | 1;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    };
    let (cx, cy, rx, ry) = (
        w as f32 * 0.5,
        h as f32 * 0.5,
        w as f32 * 0.22,
        h as f32 * 0.25,
    );
    let inside =
        |x: u32, y: u32| ((x as f32 - cx) / rx).powi(2) + ((y as f32 - cy) / ry).powi(2) <= 1.0;
    let mut truth = GrayImage::new(w, h);
    let mut depth = DepthImage::new(w, h);
    let img = RgbImage::from_fn(w, h, |x, y| {
        let o = inside(x, y);
        truth.put_pixel(x, y, Luma([if o { 255 } else { 0 }]));
        let z = if o { 600.0 } else { 700.0 } + rnd() * 4.0;
        depth.put_pixel(
            x,
            y,
            Luma([if (x * 7 + y * 13) % 23 == 0 {
                0
            } else {
                z as u16
            }]),
        );
        let c = if o { fg } else { bg };
        Rgb(c.map(|v| (v + rnd() * noise).clamp(0.0, 255.0) as u8))
    });
    (img, depth, truth)
}

fn errors(mask: &GrayImage, truth: &GrayImage) -> usize {
    mask.pixels()
        .zip(truth.pixels())
        .filter(|(a, b)| a.0[0] != b.0[0])
        .count()
}

fn no_depth() -> Option<Depth<'static, Vec<u16>>> {
    None
}

#[test]
fn two_colour_image_is_segmented_exactly() {
    for term in [DataTerm::Mixture, DataTerm::BestComponent] {
        let (img, _, truth) = scene(80, 60, 1, [200.0, 40.0, 40.0], [30.0, 60.0, 190.0], 0.0);
        let p = GrabCutParams::default().with_data_term(term);
        let seg = grabcut(&img, no_depth(), Init::Rect(Rect::new(10, 8, 60, 44)), &p).unwrap();
        assert_eq!(errors(&seg.mask(), &truth), 0, "{term:?}");
    }
}

#[test]
fn energy_never_rises_and_noisy_scene_is_found() {
    for (seed, term) in [
        (2, DataTerm::Mixture),
        (3, DataTerm::BestComponent),
        (4, DataTerm::Mixture),
    ] {
        let (img, _, truth) = scene(
            120,
            90,
            seed,
            [150.0, 110.0, 70.0],
            [110.0, 120.0, 130.0],
            60.0,
        );
        let p = GrabCutParams::default()
            .with_data_term(term)
            .with_max_iterations(12);
        let seg = grabcut(&img, no_depth(), Init::Rect(Rect::new(20, 15, 80, 60)), &p).unwrap();
        let e = seg.energies();
        assert!(!e.is_empty());
        assert!(e.windows(2).all(|w| w[1] <= w[0]), "{term:?}: {e:?}");
        // The ellipse covers ~1900 px of the 4800 in the box.
        assert!(
            errors(&seg.mask(), &truth) < 250,
            "{term:?}: {} errors",
            errors(&seg.mask(), &truth)
        );
    }
}

#[test]
fn same_output_with_one_or_two_threads_and_same_seed() {
    let (img, depth, _) = scene(
        100,
        80,
        5,
        [160.0, 120.0, 60.0],
        [100.0, 120.0, 140.0],
        50.0,
    );
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let d = Some(Depth {
                image: &depth,
                scale: 0.001,
            });
            grabcut(
                &img,
                d,
                Init::Rect(Rect::new(15, 12, 70, 56)),
                &GrabCutParams::default(),
            )
            .unwrap()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.labels(), b.labels());
    assert_eq!(a.energies(), b.energies());
    assert_eq!(a.labels(), run(2).labels());
}

#[test]
fn depth_separates_a_target_coloured_like_the_table() {
    // Same colour distribution inside and outside: colour alone cannot separate.
    let (img, depth, truth) = scene(
        120,
        90,
        6,
        [120.0, 120.0, 120.0],
        [120.0, 120.0, 120.0],
        40.0,
    );
    let rect = Init::Rect(Rect::new(20, 15, 80, 60));
    let p = GrabCutParams::default();
    let rgb = grabcut(&img, no_depth(), rect, &p).unwrap();
    let rgbd = grabcut(
        &img,
        Some(Depth {
            image: &depth,
            scale: 0.001,
        }),
        rect,
        &p,
    )
    .unwrap();
    let (e_rgb, e_rgbd) = (errors(&rgb.mask(), &truth), errors(&rgbd.mask(), &truth));
    assert!(e_rgbd * 5 < e_rgb, "RGB-D {e_rgbd} errors vs RGB {e_rgb}");
    assert!(e_rgbd < 100, "RGB-D {e_rgbd} errors");
}

#[test]
fn mask_init_refines_with_strokes() {
    let (img, _, truth) = scene(80, 60, 7, [200.0, 60.0, 40.0], [40.0, 60.0, 200.0], 20.0);
    let first = grabcut(
        &img,
        no_depth(),
        Init::Rect(Rect::new(10, 8, 60, 44)),
        &GrabCutParams::default(),
    )
    .unwrap();
    let mut labels = first.label_image();
    // A stroke of sure background inside the box, on a background pixel.
    labels.put_pixel(12, 10, Luma([Label::Background as u8]));
    let again = grabcut(
        &img,
        no_depth(),
        Init::Mask(&labels),
        &GrabCutParams::default(),
    )
    .unwrap();
    assert_eq!(again.labels()[10 * 80 + 12], Label::Background);
    assert!(errors(&again.mask(), &truth) <= errors(&first.mask(), &truth) + 5);
}

#[test]
fn bad_input_gives_typed_errors() {
    let (img, depth, _) = scene(40, 30, 8, [200.0, 0.0, 0.0], [0.0, 0.0, 200.0], 0.0);
    let p = GrabCutParams::default();
    let rect = |x, y, w, h| Init::Rect(Rect::new(x, y, w, h));
    assert!(matches!(
        grabcut(&img, no_depth(), rect(5, 5, 0, 10), &p),
        Err(Error::EmptyBox { .. })
    ));
    assert!(matches!(
        grabcut(&img, no_depth(), rect(40, 5, 10, 10), &p),
        Err(Error::BoxOutsideImage { .. })
    ));
    assert!(matches!(
        grabcut(&img, no_depth(), rect(0, 0, 40, 30), &p),
        Err(Error::NoBackground)
    ));
    assert!(matches!(
        grabcut(&img, no_depth(), rect(0, 0, 400, 300), &p),
        Err(Error::NoBackground)
    ));
    let small = DepthImage::new(10, 10);
    let d = Some(Depth {
        image: &small,
        scale: 0.001,
    });
    assert!(matches!(
        grabcut(&img, d, rect(5, 5, 10, 10), &p),
        Err(Error::DimensionMismatch { .. })
    ));
    let zeros = DepthImage::new(40, 30);
    let d = Some(Depth {
        image: &zeros,
        scale: 0.001,
    });
    assert!(matches!(
        grabcut(&img, d, rect(5, 5, 10, 10), &p),
        Err(Error::NoValidDepth)
    ));
    let d = Some(Depth {
        image: &depth,
        scale: f64::NAN,
    });
    assert!(matches!(
        grabcut(&img, d, rect(5, 5, 10, 10), &p),
        Err(Error::InvalidParameter { .. })
    ));
    let bad_mask = GrayImage::from_pixel(40, 30, Luma([7]));
    assert!(matches!(
        grabcut(&img, no_depth(), Init::Mask(&bad_mask), &p),
        Err(Error::InvalidLabel { value: 7, .. })
    ));
    let all_bg = GrayImage::from_pixel(40, 30, Luma([2]));
    assert!(matches!(
        grabcut(&img, no_depth(), Init::Mask(&all_bg), &p),
        Err(Error::NoForeground)
    ));
    let mut zero_k = GrabCutParams::default();
    zero_k.components = 0;
    assert!(matches!(
        grabcut(&img, no_depth(), rect(5, 5, 10, 10), &zero_k),
        Err(Error::InvalidParameter { .. })
    ));
    let empty = RgbImage::new(0, 0);
    assert!(grabcut(&empty, no_depth(), rect(0, 0, 1, 1), &p).is_err());
}

#[test]
fn degenerate_images_do_not_panic() {
    let p = GrabCutParams::default();
    // Constant colour: beta = 0, covariances regularised.
    let flat = RgbImage::from_pixel(20, 20, Rgb([9, 9, 9]));
    let seg = grabcut(&flat, no_depth(), Init::Rect(Rect::new(5, 5, 10, 10)), &p).unwrap();
    assert!(seg.energies().iter().all(|e| e.is_finite()));
    // One-pixel box, 1xN image, box clipped at the edge.
    let img = RgbImage::from_fn(30, 1, |x, _| Rgb([(x * 8) as u8, 0, 0]));
    grabcut(&img, no_depth(), Init::Rect(Rect::new(10, 0, 1, 1)), &p).unwrap();
    grabcut(&img, no_depth(), Init::Rect(Rect::new(25, 0, 100, 100)), &p).unwrap();
    // Two pixels.
    let two = RgbImage::from_fn(2, 1, |x, _| Rgb([x as u8 * 255, 0, 0]));
    grabcut(&two, no_depth(), Init::Rect(Rect::new(1, 0, 1, 1)), &p).unwrap();
}

#[test]
fn an_image_above_the_pixel_limit_is_refused() {
    let img = RgbImage::from_pixel(64, 64, Rgb([10, 20, 30]));
    let mut p = GrabCutParams::default();
    p.max_pixels = 64 * 63;
    let e = grabcut::<Vec<u8>, Vec<u16>>(&img, None, Init::Rect(Rect::new(8, 8, 20, 20)), &p)
        .unwrap_err();
    assert!(
        matches!(e, Error::ImageTooLarge { width: 64, height: 64, limit } if limit == 64 * 63),
        "{e}"
    );
    assert!(e.to_string().contains("max_pixels"));
}
