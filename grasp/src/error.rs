//! The facade's one error type: its own failures and those of the crates it composes.

/// Everything that can go wrong in locating and planning a grasp.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A camera model or camera.json that makes no sense; names the field.
    #[error("camera: {0}")]
    Camera(String),
    /// Colour and depth images of different sizes, or images that do not match
    /// the camera.
    #[error("{what} is {found_w}x{found_h}, expected {want_w}x{want_h}")]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// Its width.
        found_w: u32,
        /// Its height.
        found_h: u32,
        /// The expected width.
        want_w: u32,
        /// The expected height.
        want_h: u32,
    },
    /// An image too large for the job, refused before allocating it.
    #[error("{what} of {pixels} pixels is above the limit of {limit}")]
    TooLarge {
        /// What.
        what: &'static str,
        /// Its pixels.
        pixels: u64,
        /// The limit.
        limit: u64,
    },
    /// The segmentation left no target pixel (after thresholding).
    #[error("no target found in the box: {0}")]
    NoTarget(String),
    /// No valid depth reading on the target.
    #[error("no valid depth inside the target's mask ({pixels} mask pixels, none with a reading)")]
    NoDepth {
        /// Pixels in the mask.
        pixels: usize,
    },
    /// From segmentation.
    #[error(transparent)]
    Segmentation(#[from] grabcut::Error),
    /// From planning (unreachable target, collision, limits...).
    #[error(transparent)]
    Trajectory(#[from] trajectory::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
