//! Error messages without allocation: a fixed set of static strings per status code, and
//! detailed messages formatted into the caller's `PmsmFcsError.message` buffer.

use crate::*;
use core::ffi::CStr;
use core::fmt::{self, Write};

/// What `strategy` may be (`PMSM_FCS_ERR_STRATEGY`).
pub(crate) const STRATEGY_ALLOWED: &str =
    "PMSM_FCS_STRATEGY_SINGLE (0), _FULL (1), _IM (2), _BNB (3) or _SPHERE (4)";
/// What `cost` may be (`PMSM_FCS_ERR_COST`).
pub(crate) const COST_ALLOWED: &str = "PMSM_FCS_COST_L1 (0, the paper's) or _L2 (1)";

/// What was wrong, with what is needed to name the argument, its value and what is allowed.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Message {
    Null(&'static str),
    Alignment(&'static str, usize),
    NotInitialized(&'static str),
    Core(pmsm_fcs_core::Error),
    Unsigned(&'static str, u32, &'static str),
    ConfigSize(u32, usize),
    /// `node_budget` below its minimum (9 x horizon), which follows.
    NodeBudget(u32, u32),
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Message::Null(name) => write!(f, "{name} is NULL: expected a valid pointer"),
            Message::Alignment(name, addr) => write!(
                f,
                "{name} = {addr:#x} is not allowed: expected an address aligned to {PMSM_FCS_ALIGN} bytes"
            ),
            Message::NotInitialized(name) => write!(
                f,
                "{name} is not initialised: expected storage filled by a successful init"
            ),
            // The core's own words, the same as the Python ParameterError's.
            Message::Core(e) => write!(f, "{e}"),
            Message::Unsigned(name, value, allowed) => {
                write!(f, "{name} = {value} is not allowed: expected {allowed}")
            }
            Message::NodeBudget(got, min) => write!(
                f,
                "node_budget = {got} is not allowed: expected 0 (the default, \
                 {PMSM_FCS_DEFAULT_NODE_BUDGET}) or at least 9 x horizon = {min}, at most \
                 {}",
                pmsm_fcs_core::MAX_NODE_BUDGET
            ),
            Message::ConfigSize(got, want) => write!(
                f,
                "config.size = {got} is not allowed: expected {want} (sizeof(PmsmFcsConfig); \
                 fill the config with pmsm_fcs_config_default)"
            ),
        }
    }
}

/// Writes into a byte buffer, dropping what does not fit (the messages are ASCII).
struct Truncating<'a> {
    buf: &'a mut [c_char],
    len: usize,
}

impl Write for Truncating<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        // Keep one byte for the terminating NUL.
        let room = self.buf.len().saturating_sub(1 + self.len);
        for &b in s.as_bytes().iter().take(room) {
            self.buf[self.len] = b as c_char;
            self.len += 1;
        }
        Ok(())
    }
}

/// `message` as a NUL-terminated string in `buf`, truncated to fit.
pub(crate) fn write_message(buf: &mut [c_char], message: &Message) {
    if buf.is_empty() {
        return;
    }
    let mut w = Truncating { buf, len: 0 };
    // Truncating never fails; a Display impl error would only shorten the text.
    let _ = write!(w, "{message}");
    let end = w.len;
    w.buf[end] = 0;
}

/// The static description of a status code.
pub(crate) fn static_message(code: PmsmFcsStatus) -> &'static CStr {
    match code {
        PMSM_FCS_OK => c"success",
        PMSM_FCS_ERR_NULL => c"a pointer argument is NULL",
        PMSM_FCS_ERR_ALIGNMENT => c"a storage pointer is not aligned to PMSM_FCS_ALIGN bytes",
        PMSM_FCS_ERR_NOT_INITIALIZED => {
            c"the controller, PI or ESO is not initialised (never initialised, or its last init failed)"
        }
        PMSM_FCS_ERR_PARAMETER => {
            c"a parameter is not allowed (not finite, or out of its range; see PmsmFcsError.message)"
        }
        PMSM_FCS_ERR_HORIZON => {
            c"horizon is not allowed for the strategy: single 1, full 1 to 4, im 2 to 4, bnb 1 to 6, sphere 1 to 10"
        }
        PMSM_FCS_ERR_STATE_INDEX => {
            c"applied, or an entry of previous, is not a switching state: expected an integer in 0..=7"
        }
        PMSM_FCS_ERR_STRATEGY => {
            c"strategy is not allowed: expected PMSM_FCS_STRATEGY_SINGLE, _FULL, _IM, _BNB or _SPHERE"
        }
        PMSM_FCS_ERR_IM_COST => {
            c"im_cost is not allowed: expected PMSM_FCS_IM_COST_TERMINAL or _ACCUMULATED"
        }
        PMSM_FCS_ERR_COST => c"cost is not allowed: expected PMSM_FCS_COST_L1 or _L2",
        PMSM_FCS_ERR_CONFIG_SIZE => {
            c"config.size is not sizeof(PmsmFcsConfig): fill the config with pmsm_fcs_config_default"
        }
        PMSM_FCS_ERR_INTERNAL => c"internal error: a panic was caught inside the library",
        _ => c"unknown status code",
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    fn text(buf: &[c_char]) -> &str {
        let end = buf.iter().position(|&c| c == 0).expect("NUL-terminated");
        let bytes: &[u8] = unsafe { core::slice::from_raw_parts(buf.as_ptr().cast(), end) };
        core::str::from_utf8(bytes).unwrap()
    }

    #[test]
    fn a_message_names_the_argument_its_value_and_what_is_allowed() {
        let mut buf = [1 as c_char; PMSM_FCS_MESSAGE_CAPACITY];
        let e = pmsm_fcs_core::Error::parameter("ld", -1.0, "a finite number > 0");
        write_message(&mut buf, &Message::Core(e));
        assert_eq!(
            text(&buf),
            "ld = -1.0 is not allowed: expected a finite number > 0"
        );
    }

    #[test]
    fn a_long_message_is_truncated_and_terminated() {
        let mut buf = [1 as c_char; 12];
        write_message(&mut buf, &Message::ConfigSize(8, 56));
        assert_eq!(text(&buf), "config.size");
        assert_eq!(buf[11], 0);
        let mut one = [1 as c_char; 1];
        write_message(&mut one, &Message::Null("ctrl"));
        assert_eq!(one[0], 0);
        write_message(&mut [], &Message::Null("ctrl"));
    }

    #[test]
    fn every_code_has_a_static_message_the_longest_fits() {
        for code in (0..=10).chain([PMSM_FCS_ERR_INTERNAL]) {
            let m = static_message(code).to_bytes();
            assert!(!m.is_empty() && m != b"unknown status code", "{code}");
        }
        assert_eq!(static_message(-1).to_bytes(), b"unknown status code");
        // The longest detailed messages fit the buffer whole.
        let mut buf = [1 as c_char; PMSM_FCS_MESSAGE_CAPACITY];
        let m = Message::ConfigSize(u32::MAX, 56);
        write_message(&mut buf, &m);
        assert!(
            text(&buf).ends_with("pmsm_fcs_config_default)"),
            "{}",
            text(&buf)
        );
        for m in [
            Message::NodeBudget(u32::MAX, 90),
            Message::Unsigned("strategy", u32::MAX, STRATEGY_ALLOWED),
            Message::Unsigned("cost", u32::MAX, COST_ALLOWED),
        ] {
            write_message(&mut buf, &m);
            let full = std::format!("{m}");
            assert_eq!(text(&buf), full);
        }
    }

    #[test]
    fn the_allowed_texts_list_every_code_of_the_core_tables() {
        // One code per strategy and cost of the core, in its order, each named in the
        // texts an error prints.
        let strategies: std::vec::Vec<_> = STRATEGY_CODES.iter().map(|c| c.1).collect();
        assert_eq!(strategies, Strategy::ALL);
        for (k, (code, s)) in STRATEGY_CODES.iter().enumerate() {
            assert_eq!(*code as usize, k);
            let name = s.name().to_uppercase();
            let entry = std::format!("_{name} ({code})");
            assert!(STRATEGY_ALLOWED.contains(&entry), "{entry}");
            let static_text = static_message(PMSM_FCS_ERR_STRATEGY).to_str().unwrap();
            assert!(static_text.contains(&std::format!("_{name}")), "{name}");
            // The horizon message states the core's range of every strategy.
            let (lo, hi) = s.horizon_range();
            let range = if lo == hi {
                std::format!("{} {lo}", s.name())
            } else {
                std::format!("{} {lo} to {hi}", s.name())
            };
            let horizon_text = static_message(PMSM_FCS_ERR_HORIZON).to_str().unwrap();
            assert!(horizon_text.contains(&range), "{range}");
        }
        let costs: std::vec::Vec<_> = COST_CODES.iter().map(|c| c.1).collect();
        assert_eq!(costs, Cost::ALL);
        assert_eq!(COST_CODES[0], (PMSM_FCS_COST_L1, Cost::DEFAULT));
        for (k, (code, c)) in COST_CODES.iter().enumerate() {
            assert_eq!(*code as usize, k);
            let name = c.name().to_uppercase();
            assert!(
                COST_ALLOWED.contains(&std::format!("_{name} ({code}")),
                "{name}"
            );
            let static_text = static_message(PMSM_FCS_ERR_COST).to_str().unwrap();
            assert!(static_text.contains(&std::format!("_{name}")), "{name}");
        }
    }
}
