//! The motor and the config from C: defaults, and their validation into the core's types.

use crate::*;

/// The motor parameters, validated as the Python surface validates them (pole pairs 1 to
/// 10000, then the core's checks).
pub(crate) unsafe fn read_motor(motor: *const PmsmFcsMotorParams) -> Result<MotorParams, Failure> {
    let Some(m) = motor.as_ref() else {
        return Err((PMSM_FCS_ERR_NULL, Message::Null("motor")));
    };
    if !(1..=10_000).contains(&m.p) {
        return Err((
            PMSM_FCS_ERR_PARAMETER,
            Message::Unsigned("p", m.p, "an integer from 1 to 10000"),
        ));
    }
    let params = MotorParams {
        rs: m.rs,
        ld: m.ld,
        lq: m.lq,
        psi_f: m.psi_f,
        p: m.p,
        j: m.j,
        b: m.b,
        vdc: m.vdc,
        i_max: m.i_max,
    };
    params.validate().map_err(core_error)?;
    Ok(params)
}

pub(crate) fn read_config(c: &PmsmFcsConfig) -> Result<ControllerConfig, Failure> {
    if c.size as usize != size_of::<PmsmFcsConfig>() {
        return Err((
            PMSM_FCS_ERR_CONFIG_SIZE,
            Message::ConfigSize(c.size, size_of::<PmsmFcsConfig>()),
        ));
    }
    let Some(&(_, strategy)) = STRATEGY_CODES.iter().find(|(code, _)| *code == c.strategy) else {
        return Err((
            PMSM_FCS_ERR_STRATEGY,
            Message::Unsigned("strategy", c.strategy, STRATEGY_ALLOWED),
        ));
    };
    let im_cost = match c.im_cost {
        PMSM_FCS_IM_COST_TERMINAL => ImCost::Terminal,
        PMSM_FCS_IM_COST_ACCUMULATED => ImCost::Accumulated,
        other => {
            return Err((
                PMSM_FCS_ERR_IM_COST,
                Message::Unsigned(
                    "im_cost",
                    other,
                    "PMSM_FCS_IM_COST_TERMINAL (0) or _ACCUMULATED (1)",
                ),
            ))
        }
    };
    let Some(&(_, cost)) = COST_CODES.iter().find(|(code, _)| *code == c.cost) else {
        return Err((
            PMSM_FCS_ERR_COST,
            Message::Unsigned("cost", c.cost, COST_ALLOWED),
        ));
    };
    let horizon = if c.horizon == 0 {
        strategy.default_horizon()
    } else {
        c.horizon as usize
    };
    // Only sphere decoding reads the budget: the others ignore it, as the header says, so
    // their controller gets the default (which every horizon's bound admits).
    let node_budget = match c.node_budget {
        b if b == 0 || strategy != Strategy::Sphere => core_::DEFAULT_NODE_BUDGET,
        b => b,
    };
    // Checked here, in the header's names (the core would say MAX_BEAM_WIDTH, and of a float).
    if strategy == Strategy::Sphere && c.beam_width > PMSM_FCS_MAX_BEAM_WIDTH {
        return Err((
            PMSM_FCS_ERR_PARAMETER,
            Message::Unsigned(
                "beam_width",
                c.beam_width,
                "an integer from 0 (no beam) to 64 (PMSM_FCS_MAX_BEAM_WIDTH)",
            ),
        ));
    }
    if strategy == Strategy::Sphere && c.relaxed_bound > 1 {
        return Err((
            PMSM_FCS_ERR_PARAMETER,
            Message::Unsigned("relaxed_bound", c.relaxed_bound, "0 (off) or 1 (on)"),
        ));
    }
    Ok(ControllerConfig {
        ts: c.ts,
        strategy,
        horizon,
        lambda_sw: c.lambda_sw,
        im_cost,
        cost,
        angle_offset: c.angle_offset,
        node_budget,
        // Only sphere decoding reads the beam (as the budget): the others get the default.
        beam_width: if strategy == Strategy::Sphere {
            c.beam_width
        } else {
            core_::DEFAULT_BEAM_WIDTH
        },
        relaxed_bound: strategy == Strategy::Sphere && c.relaxed_bound == 1,
    })
}

// -- defaults -------------------------------------------------------------------------------

/// Fills `motor` with the paper's motor (Table 1) with `b = 0` and `i_max = 10 A`.
///
/// # Safety
/// `motor` is NULL or points to writable memory for a `PmsmFcsMotorParams`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_motor_paper(motor: *mut PmsmFcsMotorParams) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = motor.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        let m = MotorParams::paper();
        *out = PmsmFcsMotorParams {
            rs: m.rs,
            ld: m.ld,
            lq: m.lq,
            psi_f: m.psi_f,
            p: m.p,
            j: m.j,
            b: m.b,
            vdc: m.vdc,
            i_max: m.i_max,
        };
        PMSM_FCS_OK
    })
}

/// Fills `config` with the defaults (the Python `Controller`'s): IM, the strategy's default
/// horizon, `ts = 30 us`, `lambda_sw = 0`, terminal IM cost, the L1 cost (the paper's),
/// `angle_offset = 0`, the default node budget (0), no beam (0), no relaxed bound (0),
/// and `size = sizeof(PmsmFcsConfig)`.
///
/// # Safety
/// `config` is NULL or points to writable memory for a `PmsmFcsConfig`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_config_default(config: *mut PmsmFcsConfig) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = config.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = PmsmFcsConfig {
            size: size_of::<PmsmFcsConfig>() as u32,
            strategy: PMSM_FCS_STRATEGY_IM,
            horizon: 0,
            im_cost: PMSM_FCS_IM_COST_TERMINAL,
            cost: PMSM_FCS_COST_L1,
            node_budget: 0,
            beam_width: core_::DEFAULT_BEAM_WIDTH,
            relaxed_bound: 0,
            ts: 30e-6,
            lambda_sw: 0.0,
            angle_offset: 0.0,
        };
        PMSM_FCS_OK
    })
}
