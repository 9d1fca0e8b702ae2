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

/// A vector's bits, every NaN (a missing depth) made the same.
#[inline]
fn key(f: &Feature) -> [u32; 4] {
    f.map(|v| if v.is_nan() { f32::NAN } else { v }.to_bits())
}

/// A slot for `k` in a table of `2^bits` slots (Fibonacci hashing of the
/// mixed bits).
#[inline]
fn slot(k: &[u32; 4], bits: u32) -> usize {
    let mut h = 0u64;
    for &v in k {
        h = (h ^ u64::from(v)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        h ^= h >> 29;
    }
    (h.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - bits)) as usize
}

impl Palette {
    /// The palette of `features`: serial, so the order of the entries is the
    /// same with any number of threads. An open-addressing hash table, kept at
    /// most half full.
    ///
    /// # Panics
    /// With `u32::MAX` pixels or more (16 GiB of features).
    pub(crate) fn of(features: &[Feature]) -> Self {
        assert!(
            features.len() < EMPTY as usize,
            "too many pixels for a palette"
        );
        let mut colours: Vec<Feature> = Vec::new();
        let mut keys: Vec<[u32; 4]> = Vec::new();
        let mut index = Vec::with_capacity(features.len());
        let mut bits = 10u32;
        let mut table = vec![EMPTY; 1 << bits];
        for f in features {
            let k = key(f);
            let mut s = slot(&k, bits);
            let found = loop {
                match table[s] {
                    EMPTY => break None,
                    e if keys[e as usize] == k => break Some(e),
                    _ => s = (s + 1) & (table.len() - 1),
                }
            };
            let e = match found {
                Some(e) => e,
                None => {
                    let e = colours.len() as u32;
                    table[s] = e;
                    colours.push(*f);
                    keys.push(k);
                    if 2 * keys.len() > table.len() {
                        bits += 1;
                        table = vec![EMPTY; 1 << bits];
                        for (j, k) in keys.iter().enumerate() {
                            let mut s = slot(k, bits);
                            while table[s] != EMPTY {
                                s = (s + 1) & (table.len() - 1);
                            }
                            table[s] = j as u32;
                        }
                    }
                    e
                }
            };
            index.push(e);
        }
        Self { colours, index }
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
            assert_eq!(key(f), key(&p.colours[e as usize]));
        }
        let mut keys: Vec<_> = p.colours.iter().map(key).collect();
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
}
