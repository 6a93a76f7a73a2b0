//! The few transcendental functions the controller needs.
//!
//! [`sin_cos`] is our own, written out operation by operation so that the pure-Python
//! reference (`pmsm_fcs.reference.sin_cos`) repeats it bit for bit, in every build (`std`
//! or not), and so that it inlines: the platform's `sin` and `cos` (two calls per
//! decision) were a third of the time of a single-step decision. It is fdlibm's algorithm (the one in musl and in the `libm`
//! crate) without the extra-precision tail: a Cody-Waite reduction by pi/2 with a
//! three-part constant, then fdlibm's kernel polynomials on [-pi/4, pi/4]. Its error
//! against the correctly rounded result is below 2 ulp for |x| < 2^20 (unit test below);
//! larger or non-finite arguments go to the platform's functions, as in the reference.

// The constants are written with fdlibm's 21 digits (the unit test checks their bits).
#![allow(clippy::excessive_precision)]

/// `2/pi` (fdlibm's `invpio2`, the correctly rounded value) and `pi/2` in three parts
/// (fdlibm's `pio2_1`, `pio2_2`, `pio2_2t`); the first two parts have 33 significant bits,
/// so `k * PIO2_1` and `k * PIO2_2` are exact for |k| < 2^20.
const INV_PIO2: f64 = core::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.57079632673412561417e+00;
const PIO2_2: f64 = 6.07710050630396597660e-11;
const PIO2_2T: f64 = 2.02226624879595063154e-21;
/// `1.5 * 2^52`: adding and subtracting it rounds to the nearest integer (ties to even).
const ROUND: f64 = 6755399441055744.0;
/// Arguments at least this large in magnitude go to the platform's functions.
const REDUCE_LIMIT: f64 = 1048576.0;
/// Below this magnitude the reduction gives k = 0 and r = x exactly, so it is skipped.
const NO_REDUCTION: f64 = core::f64::consts::FRAC_PI_4;

/// fdlibm's `__kernel_sin` coefficients.
const S1: f64 = -1.66666666666666324348e-01;
const S2: f64 = 8.33333333332248946124e-03;
const S3: f64 = -1.98412698298579493134e-04;
const S4: f64 = 2.75573137070700676789e-06;
const S5: f64 = -2.50507602534068634195e-08;
const S6: f64 = 1.58969099521155010221e-10;
/// fdlibm's `__kernel_cos` coefficients.
const C1: f64 = 4.16666666666666019037e-02;
const C2: f64 = -1.38888888888741095749e-03;
const C3: f64 = 2.48015872894767294178e-05;
const C4: f64 = -2.75573143513906633035e-07;
const C5: f64 = 2.08757232129817482790e-09;
const C6: f64 = -1.13596475577881948265e-11;

/// `(sin r, cos r)` for |r| <= pi/4 (fdlibm's kernels with a zero tail).
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let w = z * z;
    let v = z * r;
    let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let sin = r + v * (S1 + z * ps);
    let pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_hz = 1.0 - hz;
    let cos = one_hz + (((1.0 - one_hz) - hz) + z * pc);
    (sin, cos)
}

/// `(sin x, cos x)`, the same bits as `pmsm_fcs.reference.sin_cos`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if abs(x) <= NO_REDUCTION {
        return kernel(x);
    }
    if abs(x) >= REDUCE_LIMIT || x.is_nan() {
        return platform_sin_cos(x);
    }
    let t = x * INV_PIO2 + ROUND;
    let k = t - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_2T;
    let (s, c) = kernel(r);
    // The quadrant k mod 4 is in the low bits of t (two's complement, 2^51 + k); without
    // branches: swap in odd quadrants, negate the sine in quadrants 2, 3 and the cosine in
    // quadrants 1, 2 (a sign flip is exact, like the reference's unary minus).
    let q = t.to_bits();
    let (a, b) = if q & 1 == 1 { (c, s) } else { (s, c) };
    let sin = f64::from_bits(a.to_bits() ^ ((q & 2) << 62));
    let cos = f64::from_bits(b.to_bits() ^ (((q + 1) & 2) << 62));
    (sin, cos)
}

/// The platform's sine and cosine (Python's `math.sin`, `math.cos`), for huge arguments.
#[cfg(feature = "std")]
#[inline(never)]
fn platform_sin_cos(x: f64) -> (f64, f64) {
    (x.sin(), x.cos())
}

#[cfg(not(feature = "std"))]
#[inline(never)]
fn platform_sin_cos(x: f64) -> (f64, f64) {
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

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// Distance in ulps between two finite doubles of one sign (or both near zero).
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        ((a - b) / f64::EPSILON / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)).abs()
    }

    #[test]
    fn constants_are_fdlibms() {
        assert_eq!(INV_PIO2.to_bits(), 0x3FE4_5F30_6DC9_C883);
        assert_eq!(PIO2_1.to_bits(), 0x3FF9_21FB_5440_0000);
        assert_eq!(PIO2_2.to_bits(), 0x3DD0_B461_1A60_0000);
        assert_eq!(PIO2_2T.to_bits(), 0x3BA3_198A_2E03_7073);
        assert_eq!(S1.to_bits(), 0xBFC5_5555_5555_5549);
        assert_eq!(S6.to_bits(), 0x3DE5_D93A_5ACF_D57C);
        assert_eq!(C1.to_bits(), 0x3FA5_5555_5555_554C);
        assert_eq!(C6.to_bits(), 0xBDA8_FAE9_BE88_38D4);
    }

    #[test]
    fn sin_cos_is_within_two_ulp_of_the_platform() {
        // Deterministic spread of arguments: small, around multiples of pi/4, large.
        let mut worst: f64 = 0.0;
        let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
        for n in 0..400_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            let x = match n % 4 {
                0 => (u - 0.5) * 0.2,
                1 => (u - 0.5) * 20.0,
                2 => (u - 0.5) * 2.0 * REDUCE_LIMIT,
                _ => (n / 4) as f64 * core::f64::consts::FRAC_PI_4 + (u - 0.5) * 1e-6,
            };
            let (s, c) = sin_cos(x);
            // The results near zero are compared in absolute terms (1e-16 is ~1 ulp of 1).
            let (es, ec) = (x.sin(), x.cos());
            let ds = if es.abs() > 1e-3 {
                ulps(s, es)
            } else {
                (s - es).abs() / 1.1e-16
            };
            let dc = if ec.abs() > 1e-3 {
                ulps(c, ec)
            } else {
                (c - ec).abs() / 1.1e-16
            };
            worst = worst.max(ds).max(dc);
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0, "x = {x}: ({s}, {c})");
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
    }

    #[test]
    fn no_reduction_below_pi_over_4_changes_nothing() {
        // The shortcut must give the bits of the reduction with k = 0.
        for k in 0..=10_000 {
            let x = NO_REDUCTION * (k as f64 / 10_000.0);
            for x in [x, -x] {
                let kk = (x * INV_PIO2 + ROUND) - ROUND;
                assert_eq!(kk, 0.0);
                assert_eq!(((x - kk * PIO2_1) - kk * PIO2_2) - kk * PIO2_2T, x);
            }
        }
    }

    #[test]
    fn huge_and_non_finite_arguments_use_the_platform() {
        for x in [REDUCE_LIMIT, -3e9, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), x.sin().to_bits());
            assert_eq!(c.to_bits(), x.cos().to_bits());
        }
    }
}
