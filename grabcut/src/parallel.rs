//! Deterministic parallel loops: work is cut into fixed-size chunks (never by
//! thread count) and per-chunk results are combined in chunk order, so the
//! output is the same with 1, 2 or any number of threads, and without rayon.

use crate::segment::Rect;

/// Chunk length in pixels.
pub(crate) const CHUNK: usize = 8192;

/// `f(start, end)` for each chunk of `0..n`, results in chunk order.
pub(crate) fn map_chunks<R, F>(n: usize, f: F) -> Vec<R>
where
    R: Send,
    F: Fn(usize, usize) -> R + Sync + Send,
{
    map_blocks(n, CHUNK, f)
}

/// `f(start, end)` for each block of `block` items of `0..n` (the last one
/// shorter), results in block order.
pub(crate) fn map_blocks<R, F>(n: usize, block: usize, f: F) -> Vec<R>
where
    R: Send,
    F: Fn(usize, usize) -> R + Sync + Send,
{
    let chunks = n.div_ceil(block);
    let run = |c: usize| f(c * block, ((c + 1) * block).min(n));
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        (0..chunks).into_par_iter().map(run).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        (0..chunks).map(run).collect()
    }
}

/// `f(start, slice)` over chunks of a mutable slice.
pub(crate) fn for_chunks_mut<T, F>(data: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        data.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, s)| f(c * CHUNK, s));
    }
    #[cfg(not(feature = "rayon"))]
    {
        data.chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, s)| f(c * CHUNK, s));
    }
}

/// `f(start, slice)` over chunks of a mutable slice, results in chunk order.
pub(crate) fn map_chunks_mut<T, R, F>(data: &mut [T], f: F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(usize, &mut [T]) -> R + Sync + Send,
{
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        data.par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, s)| f(c * CHUNK, s))
            .collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        data.chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, s)| f(c * CHUNK, s))
            .collect()
    }
}

/// `(a(), b())`, run in parallel.
pub(crate) fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    #[cfg(feature = "rayon")]
    {
        rayon::join(a, b)
    }
    #[cfg(not(feature = "rayon"))]
    {
        (a(), b())
    }
}

/// How many threads the loops here run on: rayon's pool, or 1 without rayon.
pub(crate) fn threads() -> usize {
    #[cfg(feature = "rayon")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "rayon"))]
    {
        1
    }
}

/// `f(item)` for each item, mutably, results in item order.
pub(crate) fn map_each_mut<T, R, F>(items: &mut [T], f: F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(&mut T) -> R + Sync + Send,
{
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        items.par_iter_mut().map(f).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        items.iter_mut().map(f).collect()
    }
}

/// The runs of `a..b` (indices into a row-major image `w` wide) that stay in
/// one row and outside `skip`.
pub(crate) fn row_runs(
    a: usize,
    b: usize,
    w: usize,
    skip: Option<Rect>,
) -> impl Iterator<Item = (usize, usize)> {
    (a / w..b.div_ceil(w)).flat_map(move |y| {
        let (r0, r1) = ((y * w).max(a), ((y + 1) * w).min(b));
        let cut = skip.filter(|s| y >= s.y as usize && y < (s.y + s.height) as usize);
        let pieces = match cut {
            Some(s) => {
                let (x0, x1) = (y * w + s.x as usize, y * w + (s.x + s.width) as usize);
                [(r0, r1.min(x0)), (r0.max(x1), r1)]
            }
            None => [(r0, r1), (r1, r1)],
        };
        pieces.into_iter().filter(|&(p, q)| p < q)
    })
}
