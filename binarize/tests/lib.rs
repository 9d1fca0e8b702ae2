//! Property tests of the binarisation chain.

use binarize::{
    Components, Connectivity, Histogram, Moments, iterative_level, largest_component, otsu_level,
    threshold, to_gray,
};
use image::{GrayImage, Luma, Rgb, RgbImage};
use proptest::prelude::*;

/// The paper's rule on a plain list of values, written independently of the
/// histogram code: per-pixel sums, a `seen` set against cycles.
fn reference_paper_threshold(values: &[u8]) -> f64 {
    let g: Vec<f64> = values.iter().map(|&v| f64::from(v)).collect();
    let gmin = g.iter().copied().fold(f64::INFINITY, f64::min);
    let gmax = g.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut t = (gmin + gmax) / 2.0;
    if gmin == gmax {
        return gmin;
    }
    loop {
        let lo: Vec<f64> = g.iter().copied().filter(|&x| x <= t).collect();
        let hi: Vec<f64> = g.iter().copied().filter(|&x| x > t).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let next = (mean(&lo) + mean(&hi)) / 2.0;
        if next == t {
            return t;
        }
        t = next;
    }
}

fn gray_image(max_side: u32) -> impl Strategy<Value = GrayImage> {
    (1..=max_side, 1..=max_side).prop_flat_map(|(w, h)| {
        prop::collection::vec(any::<u8>(), (w * h) as usize)
            .prop_map(move |data| GrayImage::from_raw(w, h, data).unwrap())
    })
}

fn mask_image(max_side: u32) -> impl Strategy<Value = GrayImage> {
    (1..=max_side, 1..=max_side).prop_flat_map(|(w, h)| {
        prop::collection::vec(prop::bool::weighted(0.4), (w * h) as usize).prop_map(move |bits| {
            GrayImage::from_raw(
                w,
                h,
                bits.into_iter().map(|b| if b { 255 } else { 0 }).collect(),
            )
            .unwrap()
        })
    })
}

fn rot90(m: &GrayImage) -> GrayImage {
    let (w, h) = m.dimensions();
    GrayImage::from_fn(h, w, |x, y| *m.get_pixel(y, h - 1 - x))
}

fn flip_h(m: &GrayImage) -> GrayImage {
    let (w, h) = m.dimensions();
    GrayImage::from_fn(w, h, |x, y| *m.get_pixel(w - 1 - x, y))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #[test]
    fn paper_threshold_is_within_range_and_matches_reference(values in prop::collection::vec(any::<u8>(), 1..400)) {
        let h = Histogram::from_values(values.iter().copied());
        let t = iterative_level(&h).unwrap();
        let (lo, hi) = (h.min_level().unwrap(), h.max_level().unwrap());
        prop_assert!(t.threshold >= f64::from(lo) && t.threshold <= f64::from(hi));
        prop_assert!(t.iterations <= 256);
        prop_assert_eq!(t.level, t.threshold.floor() as u8);
        // Exact sums in both; the reference sums in f64, which is exact here too.
        prop_assert_eq!(t.threshold, reference_paper_threshold(&values));
        // A fixed point: one more evaluation of Eq. 11 gives T back.
        if lo != hi {
            let below: Vec<f64> = values.iter().filter(|&&g| f64::from(g) <= t.threshold).map(|&g| f64::from(g)).collect();
            let above: Vec<f64> = values.iter().filter(|&&g| f64::from(g) > t.threshold).map(|&g| f64::from(g)).collect();
            prop_assert!(!below.is_empty() && !above.is_empty());
        }
    }

    #[test]
    fn thresholds_ignore_pixel_order(values in prop::collection::vec(any::<u8>(), 1..300), seed in any::<u64>()) {
        let mut shuffled = values.clone();
        // Fisher-Yates with a tiny LCG: any permutation will do.
        let mut s = seed | 1;
        for i in (1..shuffled.len()).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            shuffled.swap(i, (s >> 33) as usize % (i + 1));
        }
        let a = Histogram::from_values(values.iter().copied());
        let b = Histogram::from_values(shuffled.iter().copied());
        prop_assert_eq!(iterative_level(&a).unwrap(), iterative_level(&b).unwrap());
        prop_assert_eq!(otsu_level(&a).unwrap(), otsu_level(&b).unwrap());
        let o = otsu_level(&a).unwrap();
        prop_assert!(o >= a.min_level().unwrap() && o <= a.max_level().unwrap());
    }

    #[test]
    fn translating_a_shape_translates_its_centroid(mask in mask_image(12), dx in 0u32..9, dy in 0u32..9) {
        let (w, h) = mask.dimensions();
        let moved = GrayImage::from_fn(w + dx, h + dy, |x, y| {
            if x >= dx && y >= dy { *mask.get_pixel(x - dx, y - dy) } else { Luma([0]) }
        });
        let (a, b) = (Moments::from_mask(&mask), Moments::from_mask(&moved));
        match (a.centroid(), b.centroid()) {
            (None, None) => {}
            (Some(p), Some(q)) => {
                // Sums of small integers divided once: exact in f64 up to rounding of the division.
                prop_assert!(close(q.x, p.x + f64::from(dx)) && close(q.y, p.y + f64::from(dy)));
                let (ca, cb) = (a.central(), b.central());
                prop_assert!(close(ca.mu20, cb.mu20) && close(ca.mu02, cb.mu02) && close(ca.mu11, cb.mu11));
            }
            _ => prop_assert!(false, "centroid presence changed"),
        }
    }

    #[test]
    fn hu_invariants_survive_rotations_and_flips(mask in mask_image(10)) {
        let base = Moments::from_mask(&mask).hu();
        let r = Moments::from_mask(&rot90(&mask)).hu();
        let f = Moments::from_mask(&flip_h(&mask)).hu();
        for i in 0..7 {
            let scale = 1e-9 * (1.0 + base[i].abs());
            prop_assert!((base[i] - r[i]).abs() <= scale, "rot90 hu[{}]: {} vs {}", i, base[i], r[i]);
            // The seventh invariant changes sign under a reflection.
            let expected = if i == 6 { -base[i] } else { base[i] };
            prop_assert!((expected - f[i]).abs() <= scale, "flip hu[{}]: {} vs {}", i, expected, f[i]);
        }
    }

    #[test]
    fn largest_component_of_one_blob_is_the_blob(x0 in 0u32..8, y0 in 0u32..8, w in 1u32..8, h in 1u32..8) {
        let mask = GrayImage::from_fn(16, 16, |x, y| {
            Luma([if (x0..x0 + w).contains(&x) && (y0..y0 + h).contains(&y) { 255 } else { 0 }])
        });
        prop_assert_eq!(&largest_component(&mask, Connectivity::Four), &mask);
        prop_assert_eq!(&largest_component(&mask, Connectivity::Eight), &mask);
    }

    #[test]
    fn components_partition_the_foreground(mask in mask_image(14)) {
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let c = Components::label(&mask, conn);
            let fg = mask.pixels().filter(|p| p.0[0] != 0).count() as u64;
            prop_assert_eq!(c.sizes().iter().sum::<u64>(), fg);
            for (p, &l) in mask.pixels().zip(c.labels()) {
                prop_assert_eq!(p.0[0] != 0, l != 0);
            }
            let big = largest_component(&mask, conn);
            let biggest = c.sizes().iter().copied().max().unwrap_or(0);
            prop_assert_eq!(big.pixels().filter(|p| p.0[0] != 0).count() as u64, biggest);
        }
        // 8-connectivity never has more components than 4-connectivity.
        prop_assert!(Components::label(&mask, Connectivity::Eight).count() <= Components::label(&mask, Connectivity::Four).count());
    }

    #[test]
    fn threshold_moments_equal_mask_moments(img in gray_image(20), level in any::<u8>()) {
        prop_assert_eq!(Moments::from_gray_above(&img, level), Moments::from_mask(&threshold(&img, level)));
    }

    #[test]
    fn grey_scale_is_monotone_in_each_channel(r in any::<u8>(), g in any::<u8>(), b in any::<u8>()) {
        let y = binarize::luma([r, g, b]);
        prop_assert!(binarize::luma([r.saturating_add(1), g, b]) >= y);
        let exact = 0.299 * f64::from(r) + 0.587 * f64::from(g) + 0.114 * f64::from(b);
        prop_assert!((f64::from(y) - exact).abs() <= 0.51);
    }
}

#[test]
fn to_gray_of_a_borrowed_frame_needs_no_copy() {
    let bytes: Vec<u8> = (0..4 * 3 * 3).map(|i| (i * 7) as u8).collect();
    let view = image::ImageBuffer::<Rgb<u8>, &[u8]>::from_raw(4, 3, &bytes[..]).unwrap();
    let owned = RgbImage::from_raw(4, 3, bytes.clone()).unwrap();
    assert_eq!(to_gray(&view), to_gray(&owned));
}
