//! One decision per control period, cold or warm-started.

use crate::*;

/// The decision written when a call fails: state 0 (a zero vector), flagged `fault`, so
/// that a caller that ignores the status still applies a harmless vector.
const FAILED: PmsmFcsDecision = PmsmFcsDecision {
    state: 0,
    horizon: 0,
    cost: f64::INFINITY,
    evaluations: [0; PMSM_FCS_MAX_HORIZON],
    sequence_len: 1,
    sequence: [0; PMSM_FCS_MAX_HORIZON],
    limited: false,
    fault: true,
    budget_hit: false,
};

/// The body of both decide calls: `previous` is the warm start (empty: none);
/// `previous_ok` is false when an entry of the caller's warm start past those in
/// `previous` is not a state (reported after `applied`, in the core's order).
unsafe fn decide_into(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    previous: &[u8],
    previous_ok: bool,
    out: &mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    *out = FAILED;
    let inner = match controller_ref(ctrl) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let Some(m) = m.as_ref() else {
        return PMSM_FCS_ERR_NULL;
    };
    if m.applied >= 8 || !previous_ok {
        return PMSM_FCS_ERR_STATE_INDEX;
    }
    let measurement = Measurement {
        i_d: m.i_d,
        i_q: m.i_q,
        theta_e: m.theta_e,
        w_e: m.w_e,
        i_d_ref: m.i_d_ref,
        i_q_ref: m.i_q_ref,
        applied: m.applied as u8,
    };
    // decide_with with no warm start is decide (the Python binding calls it the same way).
    match inner.decide_with(&measurement, previous) {
        Ok(o) => {
            let d = o.decision;
            *out = PmsmFcsDecision {
                state: d.state as u32,
                horizon: d.horizon as u32,
                cost: d.cost,
                evaluations: d.evaluations,
                sequence_len: o.sequence_len as u32,
                sequence: o.sequence,
                limited: d.limited,
                fault: d.fault,
                budget_hit: o.budget_hit,
            };
            PMSM_FCS_OK
        }
        Err(e) => core_error(e).0,
    }
}

/// One decision at sample instant k: call it once per control period. Fails only for a
/// NULL or uninitialised argument or an `applied` outside 0..7; a non-finite measurement
/// gives `PMSM_FCS_OK` and a decision flagged `fault`. On failure `*out` (if `out` is not
/// NULL) holds state 0 flagged `fault`. Sphere decoding runs without a warm start here
/// (`pmsm_fcs_decide_warm`).
///
/// # Safety
/// `ctrl` points to a `PmsmFcsController` (or is NULL), `m` to a readable measurement (or
/// NULL), `out` to a writable decision (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_decide(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    out: *mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = out.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        decide_into(ctrl, m, &[], true, out)
    })
}

/// One decision with sphere decoding's warm start: `previous[0..n_previous]` is the
/// `sequence` of the previous period's decision (its first state is `m->applied`); the
/// decoder shifts it by one step and repeats its last state, which sets the first search
/// radius (the decision is the same as without it unless the node budget is hit; the
/// counts differ). `previous = NULL, n_previous = 0`, or fewer than two states: no warm
/// start. The other strategies ignore `previous`. The controller keeps nothing between
/// calls: the caller holds the sequence, and may pass the last decision's own
/// (`pmsm_fcs_decide_warm(ctrl, &m, d.sequence, d.sequence_len, &d)`: `previous` is read
/// before `*out` is written). Fails as `pmsm_fcs_decide` does, and with
/// `PMSM_FCS_ERR_NULL` for `previous = NULL` with `n_previous > 0` and
/// `PMSM_FCS_ERR_STATE_INDEX` for an entry outside 0..7.
///
/// # Safety
/// As `pmsm_fcs_decide`; `previous` is NULL or points to `n_previous` readable bytes
/// (which may lie inside `*out`).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_decide_warm(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    previous: *const u8,
    n_previous: usize,
    out: *mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    guard(|| {
        // Copied before `out` is touched, since it may point into `*out`. Only the first
        // horizon + 1 entries can matter (the shift drops one), as in the Python binding;
        // every entry is checked.
        let mut copy = [0u8; PMSM_FCS_MAX_HORIZON + 1];
        let mut used = 0;
        let mut all_states = true;
        if n_previous > 0 && !previous.is_null() {
            for k in 0..n_previous {
                let u = previous.add(k).read();
                all_states &= u < 8;
                if k < copy.len() {
                    copy[k] = u;
                    used = k + 1;
                }
            }
        }
        let Some(out) = out.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        if n_previous > 0 && previous.is_null() {
            *out = FAILED;
            return PMSM_FCS_ERR_NULL;
        }
        decide_into(ctrl, m, &copy[..used], all_states, out)
    })
}
