//! A 256-bin grey-level histogram, the input of every global threshold.

use std::ops::Deref;

use image::{ImageBuffer, Luma};

/// Counts of each grey level 0..=255.
///
/// ```
/// use binarize::Histogram;
/// let h = Histogram::from_values([0u8, 0, 7, 255]);
/// assert_eq!(h.count(0), 2);
/// assert_eq!(h.total(), 4);
/// assert_eq!((h.min_level(), h.max_level()), (Some(0), Some(255)));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Histogram {
    counts: [u64; 256],
}

impl Default for Histogram {
    fn default() -> Self {
        Self { counts: [0; 256] }
    }
}

impl Histogram {
    /// The histogram of every pixel of a grey image.
    #[must_use]
    pub fn from_image<C>(image: &ImageBuffer<Luma<u8>, C>) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        let n = image.width() as usize * image.height() as usize;
        Self::from_values(image.as_raw()[..n].iter().copied())
    }

    /// The histogram of any sequence of grey values (for instance the pixels
    /// under a mask only).
    #[must_use]
    pub fn from_values<I: IntoIterator<Item = u8>>(values: I) -> Self {
        // Four interleaved sub-histograms break the store-to-load dependency when
        // neighbouring pixels share a level, which is the common case.
        let mut sub = [[0u64; 256]; 4];
        let mut it = values.into_iter();
        'outer: loop {
            for s in sub.iter_mut() {
                match it.next() {
                    Some(v) => s[usize::from(v)] += 1,
                    None => break 'outer,
                }
            }
        }
        let mut counts = [0u64; 256];
        for (i, c) in counts.iter_mut().enumerate() {
            *c = sub.iter().map(|s| s[i]).sum();
        }
        Self { counts }
    }

    /// A histogram from explicit counts.
    #[must_use]
    pub fn from_counts(counts: [u64; 256]) -> Self {
        Self { counts }
    }

    /// The count of every level.
    #[must_use]
    pub fn counts(&self) -> &[u64; 256] {
        &self.counts
    }

    /// The count of one level.
    #[must_use]
    pub fn count(&self, level: u8) -> u64 {
        self.counts[usize::from(level)]
    }

    /// The number of values counted.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The lowest level with a non-zero count (`None` if empty).
    #[must_use]
    pub fn min_level(&self) -> Option<u8> {
        self.counts.iter().position(|&c| c > 0).map(|i| i as u8)
    }

    /// The highest level with a non-zero count (`None` if empty).
    #[must_use]
    pub fn max_level(&self) -> Option<u8> {
        self.counts.iter().rposition(|&c| c > 0).map(|i| i as u8)
    }

    /// Count and sum of the levels in `lo..=hi`, as exact integers.
    pub(crate) fn count_and_sum(&self, lo: u8, hi: u8) -> (u64, u64) {
        let (lo, hi) = (usize::from(lo), usize::from(hi));
        if lo > hi {
            return (0, 0);
        }
        self.counts[lo..=hi]
            .iter()
            .zip(lo as u64..)
            .fold((0, 0), |(n, s), (&c, g)| (n + c, s + c * g))
    }
}
