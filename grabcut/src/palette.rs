//! The distinct feature vectors of an image, and which one each pixel has.
//!
//! GrabCut's model work per pixel (k-means, the costs under both mixtures, the
//! statistics of a refit) depends on the pixel's feature vector alone, and a
//! photo has several times fewer distinct colours than pixels: 4.2x fewer
//! outside the box and 2.8x fewer inside it, over the 34 GrabCut benchmark
//! photos. So that work is done once per distinct vector, weighted by how
//! many pixels have it; the result is the same as pixel by pixel (up to the
//! order of floating-point sums).

use crate::feature::Feature;

/// An empty slot of the hash table.
const EMPTY: u32 = u32::MAX;

/// The distinct feature vectors of an image.
#[derive(Debug, Clone)]
pub(crate) struct Palette {
    /// The distinct vectors, in the order they first appear.
    pub(crate) colours: Vec<Feature>,
    /// Each pixel's vector, as an index into `colours`.
    pub(crate) index: Vec<u32>,
}

/// How a palette tells vectors apart: a key per vector, equal exactly when
/// the vectors are (every NaN, a missing depth, counting as one value).
trait Key: Copy + Eq {
    /// Whether the vector has a key of this kind (checked for every pixel,
    /// in one pass, before any is listed).
    fn fits(f: &Feature) -> bool;
    /// The key of a vector that fits.
    fn of(f: &Feature) -> Self;
    /// A well-mixed hash of the key; slots are taken from its top bits.
    fn hash(&self) -> u64;
}

/// Any vector: its bits.
impl Key for [u32; 4] {
    #[inline]
    fn fits(_: &Feature) -> bool {
        true
    }

    #[inline]
    fn of(f: &Feature) -> Self {
        f.map(|v| if v.is_nan() { f32::NAN } else { v }.to_bits())
    }

    #[inline]
    fn hash(&self) -> u64 {
        let lo = u64::from(self[0]) | u64::from(self[1]) << 32;
        let hi = u64::from(self[2]) | u64::from(self[3]) << 32;
        (lo.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ hi).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
    }
}

/// A colour of 8-bit channels without depth (a photo's pixel): 24 bits, so
/// a slot takes 8 bytes instead of 20.
impl Key for u32 {
    #[inline]
    fn fits(f: &Feature) -> bool {
        // `as` saturates (NaN to 0): a channel is a byte exactly when it
        // survives the round trip (-0 counts as 0, which it equals).
        let byte = |v: f32| (v as u32).min(255) as f32 == v;
        f[3].is_nan() & byte(f[0]) & byte(f[1]) & byte(f[2])
    }

    #[inline]
    fn of(f: &Feature) -> Self {
        f[0] as u32 | (f[1] as u32) << 8 | (f[2] as u32) << 16
    }

    #[inline]
    fn hash(&self) -> u64 {
        u64::from(*self).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }
}

/// An open-addressing hash table from keys to entries, kept at most half
/// full; a slot holds its key, so a probe reads one place.
struct Table<K> {
    slots: Vec<(K, u32)>,
    bits: u32,
}

impl<K: Key> Table<K> {
    fn new(bits: u32, blank: K) -> Self {
        Self {
            slots: vec![(blank, EMPTY); 1 << bits],
            bits,
        }
    }

    /// The slot holding `k`, or the empty one where it goes.
    #[inline]
    fn find(&self, k: K) -> usize {
        let mask = self.slots.len() - 1;
        let mut s = (k.hash() >> (64 - self.bits)) as usize;
        loop {
            let (key, e) = self.slots[s];
            if e == EMPTY || key == k {
                return s;
            }
            s = (s + 1) & mask;
        }
    }
}

impl Palette {
    /// The palette of `features`: serial, so the order of the entries is the
    /// same with any number of threads.
    ///
    /// # Panics
    /// With `u32::MAX` pixels or more (16 GiB of features).
    pub(crate) fn of(features: &[Feature]) -> Self {
        assert!(
            features.len() < EMPTY as usize,
            "too many pixels for a palette"
        );
        Self::with_keys::<u32>(features, 0).unwrap_or_else(|| {
            Self::with_keys::<[u32; 4]>(features, [0; 4]).expect("every vector has its bits")
        })
    }

    /// The palette, if every vector has a key of type `K`.
    fn with_keys<K: Key>(features: &[Feature], blank: K) -> Option<Self> {
        if !features.iter().fold(true, |all, f| all & K::fits(f)) {
            return None;
        }
        let mut colours: Vec<Feature> = Vec::new();
        let mut index = Vec::with_capacity(features.len());
        let mut table = Table::new(12, blank);
        // Neighbouring pixels often share a colour: the last one is checked first.
        let mut last = (blank, EMPTY);
        for f in features {
            let k = K::of(f);
            if last.1 != EMPTY && last.0 == k {
                index.push(last.1);
                continue;
            }
            let s = table.find(k);
            let e = match table.slots[s].1 {
                EMPTY => {
                    let e = colours.len() as u32;
                    table.slots[s] = (k, e);
                    colours.push(*f);
                    if 2 * colours.len() > table.slots.len() {
                        let mut bigger = Table::new(table.bits + 1, blank);
                        for &(k, e) in table.slots.iter().filter(|s| s.1 != EMPTY) {
                            let s = bigger.find(k);
                            bigger.slots[s] = (k, e);
                        }
                        table = bigger;
                    }
                    e
                }
                e => e,
            };
            last = (k, e);
            index.push(e);
        }
        Some(Self { colours, index })
    }

    /// The number of distinct vectors.
    pub(crate) fn len(&self) -> usize {
        self.colours.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexes_every_pixel_to_its_own_vector_once() {
        let mut rng = crate::rng::SplitMix64::new(7);
        // Few values, so that vectors repeat; some depths missing, with two
        // different NaNs that must count as one.
        let other_nan = f32::from_bits(f32::NAN.to_bits() | 1);
        let features: Vec<Feature> = (0..20_000)
            .map(|_| {
                let v: [u64; 4] = std::array::from_fn(|_| rng.next_u64());
                let d = match v[3] % 3 {
                    0 => f32::NAN,
                    1 => other_nan,
                    _ => 0.5,
                };
                [(v[0] % 6) as f32, (v[1] % 6) as f32, (v[2] % 6) as f32, d]
            })
            .collect();
        let p = Palette::of(&features);
        assert_eq!(p.index.len(), features.len());
        // 6^3 colours, each with depth 0.5 or missing.
        assert_eq!(p.len(), 2 * 216);
        for (f, &e) in features.iter().zip(&p.index) {
            assert_eq!(<[u32; 4]>::of(f), <[u32; 4]>::of(&p.colours[e as usize]));
        }
        let mut keys: Vec<_> = p.colours.iter().map(<[u32; 4]>::of).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), p.len(), "an entry is listed twice");
        // First appearance order.
        assert_eq!(p.index[0], 0);
        assert!(
            p.index
                .iter()
                .scan(0, |m, &e| {
                    let ok = e <= *m + 1;
                    *m = (*m).max(e);
                    Some(ok)
                })
                .all(|ok| ok)
        );
    }

    /// Photo colours take the compact keys; the result is the one the full
    /// bits give. A colour off the byte grid (or a depth) makes the whole
    /// palette fall back to the full bits.
    #[test]
    fn compact_keys_give_the_full_keys_palette() {
        let mut rng = crate::rng::SplitMix64::new(11);
        let mut features: Vec<Feature> = (0..50_000)
            .map(|_| {
                let v = rng.next_u64();
                let c = |s: u32| ((v >> s) % 40 * 6) as f32;
                [c(0), c(8), c(16), f32::NAN]
            })
            .collect();
        let compact = Palette::with_keys::<u32>(&features, 0).expect("8-bit colours");
        let full = Palette::with_keys::<[u32; 4]>(&features, [0; 4]).expect("always");
        assert_eq!(compact.index, full.index);
        assert!(
            compact
                .colours
                .iter()
                .zip(&full.colours)
                .all(|(a, b)| a[..3] == b[..3])
        );
        assert_eq!(compact.index, Palette::of(&features).index);
        for odd in [
            [0.5, 0.0, 0.0, f32::NAN],
            [256.0, 0.0, 0.0, f32::NAN],
            [1.0, 2.0, 3.0, 0.25],
        ] {
            assert!(!<u32 as Key>::fits(&odd), "{odd:?}");
            features[7] = odd;
            assert!(Palette::with_keys::<u32>(&features, 0).is_none());
            let p = Palette::of(&features);
            assert_eq!(
                <[u32; 4]>::of(&p.colours[p.index[7] as usize]),
                <[u32; 4]>::of(&odd)
            );
        }
    }
}
