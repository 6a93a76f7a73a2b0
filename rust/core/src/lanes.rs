//! Arrays built lane by lane, always inlined.
//!
//! `core::array::from_fn` is only `#[inline]`: where the optimiser keeps it out of line,
//! its body is compiled once for the crate's baseline features, and a search compiled for
//! wider vectors (`crate::simd`) would call into that copy (measured: full-3 at AVX2 no
//! faster than at SSE2 until the hot paths used this instead). The closure is called from
//! one place only, so that it is inlined too.

/// A lane's value type, with a value to fill an array before it is written.
pub trait Lane: Copy {
    const FILL: Self;
}

impl Lane for f64 {
    const FILL: Self = 0.0;
}

impl Lane for usize {
    const FILL: Self = 0;
}

impl Lane for u128 {
    const FILL: Self = 0;
}

impl Lane for bool {
    const FILL: Self = false;
}

impl<T: Lane, const N: usize> Lane for [T; N] {
    const FILL: Self = [T::FILL; N];
}

impl<A: Lane, B: Lane, C: Lane, D: Lane> Lane for (A, B, C, D) {
    const FILL: Self = (A::FILL, B::FILL, C::FILL, D::FILL);
}

/// `[f(0), f(1), ..., f(N - 1)]`, as `core::array::from_fn`, inlined into the caller.
#[inline(always)]
pub fn from_fn<T: Lane, const N: usize>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut out = [T::FILL; N];
    for (n, x) in out.iter_mut().enumerate() {
        *x = f(n);
    }
    out
}
