//! Runtime choice of the vector instructions for single step, full N-step enumeration and
//! the IM search, in the one portable build.
//!
//! The portable build targets baseline x86-64 (SSE2: two doubles per register, two-operand
//! instructions). These searches are wide, independent lane-by-lane arithmetic, and on
//! a CPU with AVX2 (VEX encoding: three operands, fewer register copies) or AVX-512F
//! (eight doubles per register: the eight children of a node in one register) the same
//! source compiles to fewer instructions. [`run`] compiles a [`Kernel`] three times, once
//! per [`Level`], and calls the best one the CPU has (detected once, `std` only), or the
//! one a caller capped it to ([`set_cap`]).
//!
//! **Same numbers at every level.** Only the instruction encoding and width change: each
//! lane computes the same IEEE operations in the same order. No fused multiply-add is
//! formed (Rust never contracts `a * b + c`, with or without the `fma` feature that
//! AVX-512F implies), min and abs are exact, and the reductions keep their order. The
//! tests run every available level against the baseline and the reference, bit for bit.
//!
//! **Why `unsafe` here and nowhere else.** A function compiled with a target feature may
//! only be called where the CPU has it; calling it is `unsafe` because the compiler cannot
//! check that. The only calls are in [`run`], each behind a [`Level`] that [`active`]
//! returned, and [`active`] never returns a level above [`available`] (a cap only lowers
//! it), which comes from the CPU's own report (`is_x86_feature_detected!`) or, without
//! `std`, from the features the build enables for every function anyway.

use core::sync::atomic::{AtomicU8, Ordering};

/// Which vector instructions the searches use, in increasing order of width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum Level {
    /// What the build targets for every function (SSE2 on x86-64).
    Baseline = 0,
    /// AVX2 (x86-64): 256-bit registers, three-operand (VEX) encoding.
    Avx2 = 1,
    /// AVX-512F (x86-64): 512-bit registers, eight doubles each.
    Avx512 = 2,
}

impl Level {
    /// Every level, in increasing order.
    pub const ALL: [Level; 3] = [Level::Baseline, Level::Avx2, Level::Avx512];

    /// The level's name: `baseline`, `avx2`, `avx512`.
    pub const fn name(self) -> &'static str {
        match self {
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    /// The levels from the baseline up to `top`, in increasing order.
    pub fn up_to(top: Level) -> impl Iterator<Item = Level> {
        Level::ALL.into_iter().filter(move |&l| l <= top)
    }

    /// The level named `name` ([`Level::name`]).
    pub fn from_name(name: &str) -> Option<Level> {
        Level::ALL.into_iter().find(|l| l.name() == name)
    }

    fn from_u8(v: u8) -> Level {
        match v {
            0 => Level::Baseline,
            1 => Level::Avx2,
            _ => Level::Avx512,
        }
    }
}

/// Work that [`run`] compiles once per level. `L` is the number of nodes the full
/// search's leaf pass handles side by side at that level (the width that measured fastest:
/// 2 for SSE2 and AVX2, 8 for AVX-512F).
///
/// The implementation must be `#[inline(always)]`, and so must everything it calls that
/// should use the wider instructions: only code inlined into [`run`]'s per-level functions
/// is compiled with their features.
pub trait Kernel {
    type Output;
    fn run<const L: usize>(self) -> Self::Output;
}

/// The level the CPU supports (the widest of [`Level::ALL`] whose features it has).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
pub fn available() -> Level {
    if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx2") {
        Level::Avx512
    } else if std::is_x86_feature_detected!("avx2") {
        Level::Avx2
    } else {
        Level::Baseline
    }
}

/// The level the CPU supports; without `std` (no detection), the one the build enables
/// for every function.
#[cfg(not(all(feature = "std", target_arch = "x86_64")))]
pub fn available() -> Level {
    if cfg!(all(target_arch = "x86_64", target_feature = "avx512f")) {
        Level::Avx512
    } else if cfg!(all(target_arch = "x86_64", target_feature = "avx2")) {
        Level::Avx2
    } else {
        Level::Baseline
    }
}

/// `u8::MAX` until first used; then `min(available(), cap)`.
static ACTIVE: AtomicU8 = AtomicU8::new(u8::MAX);
/// The cap set by [`set_cap`] (none: `Avx512`).
static CAP: AtomicU8 = AtomicU8::new(Level::Avx512 as u8);

/// The level [`run`] uses: [`available`], lowered to the cap of [`set_cap`].
#[inline(always)]
pub fn active() -> Level {
    match ACTIVE.load(Ordering::Relaxed) {
        u8::MAX => refresh(),
        v => Level::from_u8(v),
    }
}

/// Recomputes [`active`] from the CPU and the cap.
#[cold]
fn refresh() -> Level {
    let level = available().min(Level::from_u8(CAP.load(Ordering::Relaxed)));
    ACTIVE.store(level as u8, Ordering::Relaxed);
    level
}

/// Caps the level [`run`] uses at `cap` (process-wide: every controller, every thread)
/// and returns the level that was active. A cap above [`available`] leaves the
/// available level: it never enables instructions the CPU lacks. Results do not depend
/// on the level (module docs), only speed does; the cap exists to compare levels side by
/// side and to test each one.
pub fn set_cap(cap: Level) -> Level {
    let previous = active();
    CAP.store(cap as u8, Ordering::Relaxed);
    refresh();
    previous
}

/// Runs `kernel` with the widest instructions that [`active`] allows, up to `widest`
/// (the widest that makes this work faster: wider is not always faster).
#[inline(always)]
pub fn run<K: Kernel>(kernel: K, widest: Level) -> K::Output {
    match active().min(widest) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `active()` returned Avx512 (a `min` never raises it), so the CPU has
        // AVX-512F and AVX2 (module docs).
        Level::Avx512 => unsafe { x86::avx512(kernel) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `active()` returned Avx2 or above, so the CPU has AVX2.
        Level::Avx2 => unsafe { x86::avx2(kernel) },
        _ => baseline(kernel),
    }
}

/// `kernel` with the build's own features; out of line like the other levels, so that
/// the caller stays small (inlined, it slowed the searches beside it: IM-2 by 10 %).
#[inline(never)]
fn baseline<K: Kernel>(kernel: K) -> K::Output {
    kernel.run::<2>()
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Kernel;

    /// `kernel` compiled with AVX-512F (implies AVX2, AVX and, unused, FMA).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f,avx2")]
    pub unsafe fn avx512<K: Kernel>(kernel: K) -> K::Output {
        kernel.run::<8>()
    }

    /// `kernel` compiled with AVX2 (implies AVX; FMA is not enabled).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn avx2<K: Kernel>(kernel: K) -> K::Output {
        kernel.run::<2>()
    }
}
