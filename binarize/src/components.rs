//! Connected components of a mask, and the largest one: a threshold often
//! leaves specks beside the target, and the centroid must not be pulled by them.

use std::ops::Deref;

use image::{GrayImage, ImageBuffer, Luma};

/// Which neighbours touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Connectivity {
    /// Left, right, up, down.
    Four,
    /// The four plus the diagonals.
    #[default]
    Eight,
}

/// Labels of every pixel of a mask: 0 for background, `1..=count` for the
/// components, numbered in raster order of their first pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    width: u32,
    height: u32,
    labels: Vec<u32>,
    sizes: Vec<u64>,
}

impl Components {
    /// Labels the non-zero pixels of `mask`.
    ///
    /// ```
    /// use binarize::{Components, Connectivity};
    /// use image::GrayImage;
    /// // Two pixels touching at a corner: one component with 8-connectivity, two with 4.
    /// let m = GrayImage::from_raw(2, 2, vec![255, 0, 0, 255]).unwrap();
    /// assert_eq!(Components::label(&m, Connectivity::Eight).count(), 1);
    /// assert_eq!(Components::label(&m, Connectivity::Four).count(), 2);
    /// ```
    #[must_use]
    pub fn label<C>(mask: &ImageBuffer<Luma<u8>, C>, connectivity: Connectivity) -> Self
    where
        C: Deref<Target = [u8]>,
    {
        let (width, height) = mask.dimensions();
        let (w, h) = (width as usize, height as usize);
        let raw = &mask.as_raw()[..w * h];
        let mut labels = vec![0u32; w * h];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        let offsets: &[(isize, isize)] = match connectivity {
            Connectivity::Four => &[(-1, 0), (1, 0), (0, -1), (0, 1)],
            Connectivity::Eight => &[
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ],
        };
        for start in 0..w * h {
            if raw[start] == 0 || labels[start] != 0 {
                continue;
            }
            // Flood fill with an explicit stack: no recursion, so no stack overflow
            // on a large blob.
            let label = sizes.len() as u32 + 1;
            let mut size = 0u64;
            labels[start] = label;
            stack.push(start);
            while let Some(i) = stack.pop() {
                size += 1;
                let (x, y) = ((i % w) as isize, (i / w) as isize);
                for &(dx, dy) in offsets {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if raw[j] != 0 && labels[j] == 0 {
                        labels[j] = label;
                        stack.push(j);
                    }
                }
            }
            sizes.push(size);
        }
        Self {
            width,
            height,
            labels,
            sizes,
        }
    }

    /// The number of components.
    #[must_use]
    pub fn count(&self) -> usize {
        self.sizes.len()
    }

    /// The label of each pixel, row-major.
    #[must_use]
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// The pixel count of each component; entry `i` is label `i + 1`.
    #[must_use]
    pub fn sizes(&self) -> &[u64] {
        &self.sizes
    }

    /// The label of the largest component (the first in raster order among equals);
    /// `None` when there is none.
    #[must_use]
    pub fn largest(&self) -> Option<u32> {
        let mut best: Option<(u32, u64)> = None;
        for (i, &s) in self.sizes.iter().enumerate() {
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((i as u32 + 1, s));
            }
        }
        best.map(|(l, _)| l)
    }

    /// A 0/255 mask of one component (all zero for a label that does not exist).
    #[must_use]
    pub fn mask_of(&self, label: u32) -> GrayImage {
        let data = self
            .labels
            .iter()
            .map(|&l| if l == label && l != 0 { 255 } else { 0 })
            .collect();
        GrayImage::from_raw(self.width, self.height, data)
            .expect("labels hold width * height entries")
    }
}

/// The largest connected component of a mask, as a 0/255 mask of the same size
/// (all zero when the mask is empty). Among components of equal size the first in
/// raster order wins.
///
/// ```
/// use binarize::{largest_component, Connectivity};
/// use image::GrayImage;
/// let m = GrayImage::from_raw(5, 1, vec![255, 0, 255, 255, 0]).unwrap();
/// let big = largest_component(&m, Connectivity::Eight);
/// assert_eq!(big.into_raw(), vec![0, 0, 255, 255, 0]);
/// ```
#[must_use]
pub fn largest_component<C>(
    mask: &ImageBuffer<Luma<u8>, C>,
    connectivity: Connectivity,
) -> GrayImage
where
    C: Deref<Target = [u8]>,
{
    let comps = Components::label(mask, connectivity);
    match comps.largest() {
        Some(l) => comps.mask_of(l),
        None => GrayImage::new(mask.width(), mask.height()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_with_hole_is_one_component() {
        let m = GrayImage::from_fn(5, 5, |x, y| {
            Luma([
                if (x == 2 && y == 2) || x == 0 || y == 0 || x == 4 || y == 4 {
                    0
                } else {
                    255
                },
            ])
        });
        let c = Components::label(&m, Connectivity::Four);
        assert_eq!(c.count(), 1);
        assert_eq!(c.sizes(), &[8]);
    }

    #[test]
    fn picks_the_bigger_blob() {
        let m = GrayImage::from_fn(10, 3, |x, _| {
            Luma([if !(2..=4).contains(&x) { 255 } else { 0 }])
        });
        let c = Components::label(&m, Connectivity::Eight);
        assert_eq!(c.count(), 2);
        assert_eq!(c.sizes(), &[6, 15]);
        assert_eq!(c.largest(), Some(2));
        let big = largest_component(&m, Connectivity::Eight);
        assert_eq!(big.get_pixel(0, 0).0[0], 0);
        assert_eq!(big.get_pixel(9, 2).0[0], 255);
    }

    #[test]
    fn empty_mask() {
        let m = GrayImage::new(3, 3);
        assert_eq!(Components::label(&m, Connectivity::Four).largest(), None);
        assert_eq!(largest_component(&m, Connectivity::Four), m);
    }
}
