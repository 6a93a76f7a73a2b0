//! The library's version as C preprocessor macros, `PMSM_FCS_VERSION_MAJOR`, `_MINOR` and
//! `_PATCH` (cbindgen writes integer constants as `#define`s; `pmsm_fcs_version()` gives the
//! string of the library actually linked). They are the crate's Cargo version, checked at
//! compile time, so the header cannot name another version than the library.

/// Major version of this header's library (`pmsm_fcs_version()`: the linked one's string).
pub const PMSM_FCS_VERSION_MAJOR: u32 = 0;
/// Minor version of this header's library.
pub const PMSM_FCS_VERSION_MINOR: u32 = 2;
/// Patch version of this header's library.
pub const PMSM_FCS_VERSION_PATCH: u32 = 0;

/// The decimal number `s` (a Cargo version component).
const fn parse(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut v = 0u32;
    while i < b.len() {
        assert!(
            b[i].is_ascii_digit(),
            "a Cargo version component is decimal"
        );
        v = v * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    v
}

const _: () = assert!(
    PMSM_FCS_VERSION_MAJOR == parse(env!("CARGO_PKG_VERSION_MAJOR"))
        && PMSM_FCS_VERSION_MINOR == parse(env!("CARGO_PKG_VERSION_MINOR"))
        && PMSM_FCS_VERSION_PATCH == parse(env!("CARGO_PKG_VERSION_PATCH")),
    "PMSM_FCS_VERSION_* differ from the workspace version in Cargo.toml"
);
