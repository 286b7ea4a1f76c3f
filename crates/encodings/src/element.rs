//! The number type an encoding is written in.
//!
//! Every value either encoding produces is a small integer (the reference builds them as `int` or
//! float arrays of integers), so one conversion from `i32` is all an output element needs. `f32` is
//! exact for every value the encodings produce; `u8` suits the lossless encoding (all its values are
//! counts, flags or cook times, never negative) and saturates outside `0..=255`.

/// An output element type: `f32` (exact) or `u8` (lossless only; saturating).
pub trait Element: Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// The element for an integer feature value.
    fn from_i32(v: i32) -> Self;
    /// The element as an integer (for adding to a cell in place).
    fn to_i32(self) -> i32;
}

impl Element for f32 {
    #[inline]
    fn from_i32(v: i32) -> f32 {
        v as f32
    }
    #[inline]
    fn to_i32(self) -> i32 {
        self as i32
    }
}

impl Element for u8 {
    #[inline]
    fn from_i32(v: i32) -> u8 {
        v.clamp(0, 255) as u8
    }
    #[inline]
    fn to_i32(self) -> i32 {
        self as i32
    }
}

impl Element for i32 {
    #[inline]
    fn from_i32(v: i32) -> i32 {
        v
    }
    #[inline]
    fn to_i32(self) -> i32 {
        self
    }
}
