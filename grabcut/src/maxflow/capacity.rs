//! The capacity types a graph may hold: i32, i64, f32, f64 (a sealed trait).
//!
//! Integer graphs use checked arithmetic wherever a value can grow (an arc pair's
//! residuals sum to its two capacities; folding terminal capacities; the flow), so
//! an overflow is an error, never a wrapped result. i32 graphs count their flow in
//! i64; i64 graphs in i64, checked.

mod private {
    pub trait Sealed {}
    impl Sealed for i32 {}
    impl Sealed for i64 {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A capacity type: `i32`, `i64`, `f32` or `f64`.
pub trait Capacity:
    private::Sealed
    + Copy
    + PartialOrd
    + PartialEq
    + Default
    + std::fmt::Debug
    + std::fmt::Display
    + Send
    + Sync
    + 'static
{
    /// The type the total flow is accumulated in (wider than `Self` for i32).
    type Flow: Copy
        + PartialEq
        + PartialOrd
        + Default
        + std::fmt::Debug
        + std::fmt::Display
        + Send
        + Sync;

    /// Zero.
    const ZERO: Self;
    /// Zero flow.
    const ZERO_FLOW: Self::Flow;

    /// `self + other`, `None` on overflow (never `None` for floats).
    fn checked_add(self, other: Self) -> Option<Self>;
    /// `self - other`, `None` on overflow.
    fn checked_sub(self, other: Self) -> Option<Self>;
    /// `self + other` where the caller knows it cannot overflow (a residual bounded
    /// by a checked sum).
    fn add(self, other: Self) -> Self;
    /// `self - other` where the caller knows it cannot overflow.
    fn sub(self, other: Self) -> Self;
    /// `-self`.
    fn neg(self) -> Self;
    /// The flow value of a capacity.
    fn to_flow(self) -> Self::Flow;
    /// `flow + c`, `None` on overflow.
    fn flow_add(flow: Self::Flow, c: Self) -> Option<Self::Flow>;
    /// `flow - c`, `None` on overflow.
    fn flow_sub(flow: Self::Flow, c: Self) -> Option<Self::Flow>;
    /// `a + b` of two flows, `None` on overflow.
    fn flow_sum(a: Self::Flow, b: Self::Flow) -> Option<Self::Flow>;
    /// Whether the value is usable as a capacity: finite (and, for floats, not NaN).
    fn is_valid(self) -> bool;
    /// The value as f64, for messages and comparisons.
    fn as_f64(self) -> f64;
    /// A flow as f64.
    fn flow_as_f64(flow: Self::Flow) -> f64;
    /// A flow as a capacity, `None` if it does not fit (floats round).
    fn from_flow(flow: Self::Flow) -> Option<Self>;
}

macro_rules! int_capacity {
    ($t:ty, $flow:ty) => {
        impl Capacity for $t {
            type Flow = $flow;
            const ZERO: Self = 0;
            const ZERO_FLOW: $flow = 0;
            #[inline]
            fn checked_add(self, other: Self) -> Option<Self> {
                <$t>::checked_add(self, other)
            }
            #[inline]
            fn checked_sub(self, other: Self) -> Option<Self> {
                <$t>::checked_sub(self, other)
            }
            #[inline]
            fn add(self, other: Self) -> Self {
                self + other
            }
            #[inline]
            fn sub(self, other: Self) -> Self {
                self - other
            }
            #[inline]
            fn neg(self) -> Self {
                -self
            }
            #[inline]
            fn to_flow(self) -> $flow {
                <$flow>::from(self)
            }
            #[inline]
            fn flow_add(flow: $flow, c: Self) -> Option<$flow> {
                flow.checked_add(<$flow>::from(c))
            }
            #[inline]
            fn flow_sub(flow: $flow, c: Self) -> Option<$flow> {
                flow.checked_sub(<$flow>::from(c))
            }
            #[inline]
            fn flow_sum(a: $flow, b: $flow) -> Option<$flow> {
                a.checked_add(b)
            }
            #[inline]
            fn is_valid(self) -> bool {
                true
            }
            fn as_f64(self) -> f64 {
                self as f64
            }
            fn flow_as_f64(flow: $flow) -> f64 {
                flow as f64
            }
            #[inline]
            fn from_flow(flow: $flow) -> Option<Self> {
                <$t>::try_from(flow).ok()
            }
        }
    };
}

int_capacity!(i32, i64);
int_capacity!(i64, i64);

macro_rules! float_capacity {
    ($t:ty) => {
        impl Capacity for $t {
            type Flow = f64;
            const ZERO: Self = 0.0;
            const ZERO_FLOW: f64 = 0.0;
            #[inline]
            fn checked_add(self, other: Self) -> Option<Self> {
                Some(self + other).filter(|s| s.is_finite())
            }
            #[inline]
            fn checked_sub(self, other: Self) -> Option<Self> {
                Some(self - other).filter(|s| s.is_finite())
            }
            #[inline]
            fn add(self, other: Self) -> Self {
                self + other
            }
            #[inline]
            fn sub(self, other: Self) -> Self {
                self - other
            }
            #[inline]
            fn neg(self) -> Self {
                -self
            }
            #[inline]
            fn to_flow(self) -> f64 {
                f64::from(self)
            }
            #[inline]
            fn flow_add(flow: f64, c: Self) -> Option<f64> {
                Some(flow + f64::from(c)).filter(|s| s.is_finite())
            }
            #[inline]
            fn flow_sub(flow: f64, c: Self) -> Option<f64> {
                Some(flow - f64::from(c)).filter(|s| s.is_finite())
            }
            #[inline]
            fn flow_sum(a: f64, b: f64) -> Option<f64> {
                Some(a + b).filter(|s| s.is_finite())
            }
            #[inline]
            fn is_valid(self) -> bool {
                self.is_finite()
            }
            fn as_f64(self) -> f64 {
                f64::from(self)
            }
            fn flow_as_f64(flow: f64) -> f64 {
                flow
            }
            #[inline]
            fn from_flow(flow: f64) -> Option<Self> {
                // An f32 rounds to the nearest; past its range it is infinite.
                Some(flow as $t).filter(|c| c.is_finite())
            }
        }
    };
}

float_capacity!(f32);
float_capacity!(f64);
