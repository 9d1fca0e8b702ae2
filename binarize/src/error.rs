//! The crate's one error type.

/// Everything that can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Two images that must have the same size do not.
    #[error(
        "image size mismatch: expected {expected_width}x{expected_height}, got {width}x{height}"
    )]
    DimensionMismatch {
        /// Width the operation needs.
        expected_width: u32,
        /// Height the operation needs.
        expected_height: u32,
        /// Width that was given.
        width: u32,
        /// Height that was given.
        height: u32,
    },
    /// A threshold was asked of a histogram that counts no pixel.
    #[error("the histogram is empty: no pixel to threshold")]
    EmptyHistogram,
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that `(width, height)` equals the expected size.
pub(crate) fn check_size(expected: (u32, u32), found: (u32, u32)) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            expected_width: expected.0,
            expected_height: expected.1,
            width: found.0,
            height: found.1,
        })
    }
}
