//! The few transcendental functions the controller needs.
//!
//! With `std` they are the platform's libm, the same functions Python's `math` module
//! calls, so that the pure-Python reference agrees bit for bit. Without `std` they come
//! from the pure-Rust `libm` crate (within an ulp of the platform's).

#[cfg(feature = "std")]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Two calls rather than `sin_cos`: Python's reference calls math.sin and math.cos.
    (x.sin(), x.cos())
}

#[cfg(not(feature = "std"))]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    (libm::sin(x), libm::cos(x))
}

#[cfg(feature = "std")]
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    x.sqrt()
}

#[cfg(not(feature = "std"))]
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// |x|, exact in every build.
#[inline(always)]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}
