//! Pixel features: colour, and depth where there is a reading.
//!
//! A feature is `[r, g, b, d]` in f32, with `d` already multiplied by the depth
//! weight (feature units per metre) and NaN where the depth camera gave no
//! reading. Colour-only segmentation leaves every `d` NaN. Every model treats a
//! NaN depth as *missing*: distances and likelihoods use the colour part alone
//! (the marginal of the Gaussian), never a made-up value.

/// One pixel's feature vector.
pub(crate) type Feature = [f32; 4];

/// Whether the feature has a depth value.
#[inline]
pub(crate) fn has_depth(f: &Feature) -> bool {
    !f[3].is_nan()
}

/// Squared distance between two features, over the dimensions both have.
#[inline]
pub(crate) fn dist2(a: &Feature, b: &Feature) -> f64 {
    let mut s = 0.0f64;
    for c in 0..3 {
        let d = f64::from(a[c]) - f64::from(b[c]);
        s += d * d;
    }
    if has_depth(a) && has_depth(b) {
        let d = f64::from(a[3]) - f64::from(b[3]);
        s += d * d;
    }
    s
}
