/*
 * The C test of the pmsm-fcs C API, linked against the static library.
 *
 *   test_capi VECTORS
 *
 * 1. errors: NULL pointers, bad parameters and bad options give their codes and messages
 *    that name the argument, its value and what is allowed; a failed init leaves the
 *    controller unusable; a non-finite measurement gives a fault decision.
 * 2. vectors: VECTORS (written by tests/test_capi.py from pmsm_fcs.Controller in Python)
 *    holds measurements and, per controller configuration (strategy, horizon, cost, node
 *    budget, ...), the decisions Python made on them, without a warm start, chained
 *    (each decision warm-started from the previous one's sequence) or with the recorded
 *    warm starts the file gives. Each is decided again here (pmsm_fcs_decide or
 *    pmsm_fcs_decide_warm) and compared bit for bit: state, the bits of the cost, the
 *    horizon, the evaluations per level, limited, fault, budget_hit and the sequence.
 * 3. closed loop: the controller, the speed PI and the ESO drive a PMSM simulated by plain
 *    forward Euler (1 us steps, spec §7 equations); the currents must track their
 *    references and the speed its reference.
 *
 * Prints one line per check and "RESULT: PASS" or "RESULT: FAIL"; exit status 0 when
 * every check passed, 1 when one failed, 2 when the vectors could not be read.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pmsm_fcs.h"

#define PI 3.14159265358979323846

static int failures = 0;

#define CHECK(cond, ...)                                                                   \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            failures++;                                                                    \
            printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                         \
            printf(__VA_ARGS__);                                                           \
            printf("\n");                                                                  \
        }                                                                                  \
    } while (0)

static uint64_t bits_of(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static double double_of(uint64_t u) {
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* Every field equal, the cost's bits included (a memcmp would compare padding too). */
static int equal_decisions(const PmsmFcsDecision *a, const PmsmFcsDecision *b) {
    return a->state == b->state && a->horizon == b->horizon &&
           bits_of(a->cost) == bits_of(b->cost) &&
           memcmp(a->evaluations, b->evaluations, sizeof a->evaluations) == 0 &&
           a->sequence_len == b->sequence_len &&
           memcmp(a->sequence, b->sequence, sizeof a->sequence) == 0 &&
           a->limited == b->limited && a->fault == b->fault && a->budget_hit == b->budget_hit;
}

/* -- 1. errors ---------------------------------------------------------------------- */

static int contains(const char *haystack, const char *needle) {
    return strstr(haystack, needle) != NULL;
}

static void test_errors(void) {
    PmsmFcsMotorParams motor;
    PmsmFcsConfig config;
    PmsmFcsController ctrl;
    PmsmFcsError err;
    PmsmFcsDecision d;
    PmsmFcsMeasurement m = {0.0, 1.5, 0.3, 418.9, 0.0, 2.0, 4};
    int before = failures;

    CHECK(pmsm_fcs_abi_version() == PMSM_FCS_ABI_VERSION, "abi %u", pmsm_fcs_abi_version());
    CHECK(pmsm_fcs_controller_size() == sizeof(PmsmFcsController), "size %zu",
          pmsm_fcs_controller_size());
    CHECK(sizeof(PmsmFcsController) == PMSM_FCS_CONTROLLER_SIZE, "%zu", sizeof ctrl);
    CHECK(pmsm_fcs_align() == PMSM_FCS_ALIGN, "align %zu", pmsm_fcs_align());
    CHECK(pmsm_fcs_motor_paper(NULL) == PMSM_FCS_ERR_NULL, "motor NULL");
    CHECK(pmsm_fcs_config_default(NULL) == PMSM_FCS_ERR_NULL, "config NULL");
    CHECK(pmsm_fcs_motor_paper(&motor) == PMSM_FCS_OK, "paper motor");
    CHECK(pmsm_fcs_config_default(&config) == PMSM_FCS_OK, "default config");
    CHECK(config.size == sizeof(PmsmFcsConfig) && config.strategy == PMSM_FCS_STRATEGY_IM &&
              config.horizon == 0 && config.ts == 30e-6 && config.cost == PMSM_FCS_COST_L1 &&
              config.node_budget == 0 && config.beam_width == 0 && config.relaxed_bound == 0 &&
              config.im_cost == PMSM_FCS_IM_COST_TERMINAL,
          "defaults");

    /* The README's decision: IM-2 on the paper motor, state 3, evaluations (8, 16). */
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &config, &err) == PMSM_FCS_OK, "%s",
          err.message);
    CHECK(err.code == PMSM_FCS_OK && err.message[0] == '\0', "err cleared");
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK, "decide");
    CHECK(d.state == 3 && d.horizon == 2 && d.evaluations[0] == 8 && d.evaluations[1] == 16 &&
              d.evaluations[2] == 0 && !d.limited && !d.fault,
          "state %u horizon %u", d.state, d.horizon);
    /* A strategy without a sequence gives the applied state alone, never a budget hit. */
    CHECK(d.sequence_len == 1 && d.sequence[0] == 3 && d.sequence[1] == 0 && !d.budget_hit,
          "sequence %u: %u", d.sequence_len, d.sequence[0]);

    /* NULL pointers, in every position. */
    CHECK(pmsm_fcs_decide(NULL, &m, &d) == PMSM_FCS_ERR_NULL, "ctrl NULL");
    CHECK(d.fault && d.state == 0 && isinf(d.cost), "failed decide writes a fault decision");
    CHECK(pmsm_fcs_decide(&ctrl, NULL, &d) == PMSM_FCS_ERR_NULL, "m NULL");
    CHECK(pmsm_fcs_decide(&ctrl, &m, NULL) == PMSM_FCS_ERR_NULL, "out NULL");
    CHECK(pmsm_fcs_controller_init(NULL, &motor, &config, &err) == PMSM_FCS_ERR_NULL, "null");
    CHECK(err.code == PMSM_FCS_ERR_NULL && contains(err.message, "ctrl is NULL"), "%s",
          err.message);
    CHECK(pmsm_fcs_controller_init(&ctrl, NULL, &config, &err) == PMSM_FCS_ERR_NULL, "null");
    CHECK(contains(err.message, "motor is NULL"), "%s", err.message);
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, NULL, NULL) == PMSM_FCS_ERR_NULL, "null");

    /* A failed init leaves the controller unusable, not the old one in place. */
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_ERR_NOT_INITIALIZED, "stale ctrl");
    {
        PmsmFcsController zeroed;
        memset(&zeroed, 0, sizeof zeroed);
        CHECK(pmsm_fcs_decide(&zeroed, &m, &d) == PMSM_FCS_ERR_NOT_INITIALIZED, "zeroed");
    }
    {
        /* Misaligned storage: a controller placed one byte into a buffer. */
        static uint64_t raw[PMSM_FCS_CONTROLLER_SIZE / 8 + 1];
        PmsmFcsController *odd = (PmsmFcsController *)(void *)((char *)raw + 1);
        CHECK(pmsm_fcs_controller_init(odd, &motor, &config, &err) == PMSM_FCS_ERR_ALIGNMENT,
              "misaligned");
        CHECK(contains(err.message, "aligned to 8 bytes"), "%s", err.message);
    }

    /* Bad parameters: the message names the argument, the value and what is allowed. */
    {
        PmsmFcsMotorParams bad = motor;
        bad.ld = -1.0;
        CHECK(pmsm_fcs_controller_init(&ctrl, &bad, &config, &err) == PMSM_FCS_ERR_PARAMETER,
              "ld");
        CHECK(strcmp(err.message, "ld = -1.0 is not allowed: expected a finite number > 0") ==
                  0,
              "%s", err.message);
        bad = motor;
        bad.p = 0;
        CHECK(pmsm_fcs_controller_init(&ctrl, &bad, &config, &err) == PMSM_FCS_ERR_PARAMETER,
              "p");
        CHECK(strcmp(err.message, "p = 0 is not allowed: expected an integer from 1 to 10000") ==
                  0,
              "%s", err.message);
        bad = motor;
        bad.i_max = NAN;
        CHECK(pmsm_fcs_controller_init(&ctrl, &bad, &config, &err) == PMSM_FCS_ERR_PARAMETER,
              "i_max");
        CHECK(contains(err.message, "i_max = NaN is not allowed"), "%s", err.message);
    }
    {
        PmsmFcsConfig bad = config;
        bad.strategy = PMSM_FCS_STRATEGY_BNB;
        bad.horizon = 7;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_HORIZON, "h");
        CHECK(strcmp(err.message,
                     "horizon = 7 is not allowed for strategy 'bnb': expected 1 to 6") == 0,
              "%s", err.message);
        bad = config;
        bad.strategy = PMSM_FCS_STRATEGY_IM;
        bad.horizon = 1;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_HORIZON, "h");
        bad = config;
        bad.strategy = PMSM_FCS_STRATEGY_SPHERE;
        bad.horizon = 11;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_HORIZON, "h");
        CHECK(strcmp(err.message,
                     "horizon = 11 is not allowed for strategy 'sphere': expected 1 to 10") == 0,
              "%s", err.message);
        bad.horizon = 10;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        CHECK(pmsm_fcs_controller_horizon(&ctrl, &bad.horizon) == PMSM_FCS_OK &&
                  bad.horizon == 10,
              "horizon %u", bad.horizon);
        bad.horizon = 0; /* sphere's default horizon, 5 */
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        CHECK(pmsm_fcs_controller_horizon(&ctrl, &bad.horizon) == PMSM_FCS_OK &&
                  bad.horizon == 5,
              "horizon %u", bad.horizon);
        /* The node budget: 0 is the default, else at least 9 x horizon. */
        bad = config;
        bad.strategy = PMSM_FCS_STRATEGY_SPHERE;
        bad.horizon = 5;
        bad.node_budget = 44;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "budget");
        CHECK(strcmp(err.message, "node_budget = 44 is not allowed: expected 0 (the default, "
                                  "4000) or at least 9 x horizon = 45, at most 16777216") == 0,
              "%s", err.message);
        bad.node_budget = 45;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        /* The beam: 0 (none) to PMSM_FCS_MAX_BEAM_WIDTH; the error names it. */
        bad.beam_width = PMSM_FCS_MAX_BEAM_WIDTH + 1;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "beam");
        CHECK(strcmp(err.message, "beam_width = 65 is not allowed: expected an integer from 0 "
                                  "(no beam) to 64 (PMSM_FCS_MAX_BEAM_WIDTH)") == 0,
              "%s", err.message);
        bad.beam_width = PMSM_FCS_MAX_BEAM_WIDTH;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        /* Geyer and Quevedo's bound: 0 (off) or 1 (on); the error names it. */
        bad.relaxed_bound = 2;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "relaxed");
        CHECK(strcmp(err.message, "relaxed_bound = 2 is not allowed: expected 0 (off) or 1 (on)") ==
                  0,
              "%s", err.message);
        bad.relaxed_bound = 1;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        bad.strategy = PMSM_FCS_STRATEGY_IM; /* the others ignore them, as the header says */
        bad.horizon = 2;
        bad.beam_width = 1000;
        bad.relaxed_bound = 7;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        bad = config;
        bad.strategy = 9;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_STRATEGY, "s");
        CHECK(strcmp(err.message, "strategy = 9 is not allowed: expected PMSM_FCS_STRATEGY_SINGLE "
                                  "(0), _FULL (1), _IM (2), _BNB (3) or _SPHERE (4)") == 0,
              "%s", err.message);
        bad = config;
        bad.im_cost = 2;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_IM_COST, "i");
        CHECK(contains(err.message, "im_cost = 2 is not allowed"), "%s", err.message);
        bad = config;
        bad.cost = PMSM_FCS_COST_L2;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_OK, "%s",
              err.message);
        bad.cost = 2;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_COST, "c");
        CHECK(strcmp(err.message, "cost = 2 is not allowed: expected PMSM_FCS_COST_L1 (0, the "
                                  "paper's) or _L2 (1)") == 0,
              "%s", err.message);
        bad = config;
        bad.size = 8;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_CONFIG_SIZE,
              "size");
        CHECK(contains(err.message, "config.size = 8 is not allowed"), "%s", err.message);
        bad = config;
        bad.angle_offset = 1.5;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "a");
        CHECK(contains(err.message, "angle_offset = 1.5 is not allowed"), "%s", err.message);
        bad = config;
        bad.lambda_sw = -0.1;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "l");
        CHECK(contains(err.message, "lambda_sw = -0.1 is not allowed"), "%s", err.message);
        bad = config;
        bad.ts = 0.0;
        CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &bad, &err) == PMSM_FCS_ERR_PARAMETER,
              "ts");
        CHECK(contains(err.message, "ts = 0.0 is not allowed"), "%s", err.message);
    }

    /* Run-time inputs: a bad applied state is an error; a NaN is a fault decision. */
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &config, NULL) == PMSM_FCS_OK, "re-init");
    m.applied = 8;
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_ERR_STATE_INDEX, "applied 8");
    CHECK(d.fault && d.state == 0, "fault on error");
    m.applied = 1;
    m.i_q = NAN;
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK, "NaN measurement");
    /* V1 = 100: one transition to V0 (000), two to V7 (111). */
    CHECK(d.fault && d.state == 0 && isinf(d.cost) && d.evaluations[0] == 0, "NaN fault");
    m.applied = 4; /* V4 = 011: V7 is nearer */
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK && d.state == 7, "state %u", d.state);
    CHECK(d.sequence_len == 1 && d.sequence[0] == 7, "fault sequence");

    /* The warm start: its pointer and entries are checked; without one (NULL and 0, or a
     * single state) the decision is pmsm_fcs_decide's, bit for bit. */
    {
        PmsmFcsConfig sc = config;
        PmsmFcsController sphere;
        PmsmFcsDecision cold, warm;
        const uint8_t bad_entry[3] = {3, 8, 1};
        const uint8_t one[1] = {2};
        sc.strategy = PMSM_FCS_STRATEGY_SPHERE;
        sc.horizon = 6;
        sc.cost = PMSM_FCS_COST_L2;
        m.i_q = 1.5;
        m.applied = 4;
        CHECK(pmsm_fcs_controller_init(&sphere, &motor, &sc, &err) == PMSM_FCS_OK, "%s",
              err.message);
        CHECK(pmsm_fcs_decide(&sphere, &m, &cold) == PMSM_FCS_OK && !cold.fault, "cold");
        CHECK(cold.sequence_len == 6 && cold.sequence[0] == cold.state && cold.horizon == 6,
              "sequence_len %u", cold.sequence_len);
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, NULL, 0, &warm) == PMSM_FCS_OK &&
                  equal_decisions(&warm, &cold),
              "NULL, 0 is no warm start");
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, one, 1, &warm) == PMSM_FCS_OK &&
                  equal_decisions(&warm, &cold),
              "one state is no warm start");
        /* Warm-started from its own optimum: the same decision, found with the warm start's
         * radius (one evaluation per step past the first). */
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, cold.sequence, cold.sequence_len, &warm) ==
                      PMSM_FCS_OK &&
                  warm.state == cold.state && !warm.budget_hit,
              "warm");
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, NULL, 3, &warm) == PMSM_FCS_ERR_NULL &&
                  warm.fault && warm.state == 0,
              "previous NULL with n 3");
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, bad_entry, 3, &warm) ==
                      PMSM_FCS_ERR_STATE_INDEX &&
                  warm.fault && warm.state == 0,
              "previous entry 8");
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, bad_entry, 1, &warm) == PMSM_FCS_OK,
              "only n entries are read");
        CHECK(pmsm_fcs_decide_warm(NULL, &m, one, 1, &warm) == PMSM_FCS_ERR_NULL, "ctrl NULL");
        CHECK(pmsm_fcs_decide_warm(&sphere, NULL, one, 1, &warm) == PMSM_FCS_ERR_NULL, "m NULL");
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, one, 1, NULL) == PMSM_FCS_ERR_NULL, "out NULL");
        m.applied = 8;
        CHECK(pmsm_fcs_decide_warm(&sphere, &m, one, 1, &warm) == PMSM_FCS_ERR_STATE_INDEX,
              "applied 8");
        /* The other strategies ignore the warm start. */
        m.applied = 4;
        CHECK(pmsm_fcs_decide(&ctrl, &m, &cold) == PMSM_FCS_OK, "im cold");
        CHECK(pmsm_fcs_decide_warm(&ctrl, &m, bad_entry, 1, &warm) == PMSM_FCS_OK &&
                  equal_decisions(&warm, &cold),
              "im ignores previous");
    }

    /* Every code has a message; unknown ones too. */
    for (int code = 0; code <= 10; code++) {
        const char *msg = pmsm_fcs_error_message(code);
        CHECK(msg != NULL && strlen(msg) > 0 && !contains(msg, "unknown"), "code %d", code);
    }
    CHECK(contains(pmsm_fcs_error_message(PMSM_FCS_ERR_INTERNAL), "panic"), "internal");
    CHECK(strcmp(pmsm_fcs_error_message(12345), "unknown status code") == 0, "unknown");
    CHECK(strcmp(pmsm_fcs_error_message(PMSM_FCS_ERR_STATE_INDEX),
                 "applied, or an entry of previous, is not a switching state: expected an "
                 "integer in 0..=7") == 0,
          "state index message");

    /* Legs of the states (spec §2). */
    {
        static const uint32_t expected[8] = {0, 1, 3, 2, 6, 4, 5, 7};
        uint32_t legs = 99;
        for (uint32_t s = 0; s < 8; s++) {
            CHECK(pmsm_fcs_state_legs(s, &legs) == PMSM_FCS_OK && legs == expected[s], "V%u",
                  s);
        }
        CHECK(pmsm_fcs_state_legs(8, &legs) == PMSM_FCS_ERR_STATE_INDEX, "V8");
        CHECK(pmsm_fcs_state_legs(0, NULL) == PMSM_FCS_ERR_NULL, "legs NULL");
    }

    /* Speed blocks: bad gains, uninitialised storage, NaN inputs keep the state. */
    {
        PmsmFcsSpeedPi pi;
        PmsmFcsEso eso;
        double out = 0.0, z1 = 1.0, z2 = 1.0;
        memset(&pi, 0, sizeof pi);
        memset(&eso, 0, sizeof eso);
        CHECK(pmsm_fcs_speed_pi_output(&pi, 1.0, 0.0, &out) == PMSM_FCS_ERR_NOT_INITIALIZED,
              "pi");
        CHECK(pmsm_fcs_speed_pi_set_integral(&pi, 1.0, &err) == PMSM_FCS_ERR_NOT_INITIALIZED,
              "pi");
        CHECK(contains(err.message, "pi is not initialised"), "%s", err.message);
        CHECK(pmsm_fcs_eso_update(&eso, 1.0, 0.0) == PMSM_FCS_ERR_NOT_INITIALIZED, "eso");
        CHECK(pmsm_fcs_speed_pi_init(&pi, -1.0, 0.0, 3e-4, 10.0, &err) ==
                  PMSM_FCS_ERR_PARAMETER,
              "kp");
        CHECK(strcmp(err.message, "kp = -1.0 is not allowed: expected a finite number >= 0") ==
                  0,
              "%s", err.message);
        CHECK(pmsm_fcs_eso_init_paper(&eso, &motor, 3e-4, 0.0, &err) == PMSM_FCS_ERR_PARAMETER,
              "alpha");
        CHECK(contains(err.message, "alpha = 0.0 is not allowed"), "%s", err.message);
        CHECK(pmsm_fcs_speed_pi_init_bandwidth(&pi, &motor, 3e-4, 50.0, &err) == PMSM_FCS_OK,
              "%s", err.message);
        CHECK(pmsm_fcs_speed_pi_output(&pi, 10.0, 0.0, &out) == PMSM_FCS_OK && out > 0.0,
              "pi out %g", out);
        CHECK(pmsm_fcs_speed_pi_output(&pi, 10.0, 0.0, NULL) == PMSM_FCS_ERR_NULL, "out NULL");
        CHECK(pmsm_fcs_speed_pi_update(&pi, 10.0, 0.0, out) == PMSM_FCS_OK, "update");
        CHECK(pmsm_fcs_speed_pi_integral(&pi, &z1) == PMSM_FCS_OK && z1 > 0.0, "int %g", z1);
        CHECK(pmsm_fcs_speed_pi_update(&pi, NAN, 0.0, out) == PMSM_FCS_OK, "update NaN");
        CHECK(pmsm_fcs_speed_pi_integral(&pi, &z2) == PMSM_FCS_OK && z2 == z1, "NaN kept");
        CHECK(pmsm_fcs_speed_pi_set_integral(&pi, INFINITY, &err) == PMSM_FCS_ERR_PARAMETER,
              "integral inf");
        CHECK(contains(err.message, "integral = inf is not allowed"), "%s", err.message);
        CHECK(pmsm_fcs_eso_init_paper(&eso, &motor, 3e-4, 125.7, &err) == PMSM_FCS_OK, "%s",
              err.message);
        CHECK(pmsm_fcs_eso_reset(&eso, 5.0, 0.5, &err) == PMSM_FCS_OK, "reset");
        CHECK(pmsm_fcs_eso_state(&eso, &z1, &z2) == PMSM_FCS_OK && z1 == 5.0 && z2 == 0.5,
              "state %g %g", z1, z2);
        CHECK(pmsm_fcs_eso_reset(&eso, NAN, 0.0, &err) == PMSM_FCS_ERR_PARAMETER, "reset NaN");
        CHECK(contains(err.message, "z1 = NaN is not allowed"), "%s", err.message);
        CHECK(pmsm_fcs_eso_update(&eso, INFINITY, 0.0) == PMSM_FCS_OK, "update inf");
        CHECK(pmsm_fcs_eso_state(&eso, &z1, NULL) == PMSM_FCS_OK && z1 == 5.0, "kept %g", z1);
        CHECK(pmsm_fcs_eso_output(&eso, NAN, &out) == PMSM_FCS_OK && isfinite(out) &&
                  fabs(out) <= motor.i_max,
              "eso out %g", out);
    }
    printf("errors: %s\n", failures == before ? "ok" : "FAILED");
}

/* -- 1b. what the header promises about node_budget and a controller's lifetime ----- */

static void test_lifetime(void) {
    PmsmFcsMotorParams motor;
    PmsmFcsConfig config, odd;
    PmsmFcsController ctrl, plain;
    PmsmFcsError err;
    PmsmFcsDecision d, want;
    PmsmFcsMeasurement m = {0.0, 1.5, 0.3, 418.9, 0.0, 2.0, 4};
    PmsmFcsSpeedPi pi;
    PmsmFcsEso eso;
    double out = 0.0;
    uint32_t s;
    int before = failures;

    pmsm_fcs_motor_paper(&motor);
    pmsm_fcs_config_default(&config);
    /* The strategies other than sphere ignore node_budget (the header): any value, even one
     * sphere would refuse, gives the decision of the default. */
    for (s = PMSM_FCS_STRATEGY_SINGLE; s <= PMSM_FCS_STRATEGY_BNB; s++) {
        uint32_t budgets[3] = {1, 17, 4294967295u};
        int k;
        config.strategy = s;
        CHECK(pmsm_fcs_controller_init(&plain, &motor, &config, &err) == PMSM_FCS_OK, "%s",
              err.message);
        CHECK(pmsm_fcs_decide(&plain, &m, &want) == PMSM_FCS_OK, "decide");
        for (k = 0; k < 3; k++) {
            odd = config;
            odd.node_budget = budgets[k];
            CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &odd, &err) == PMSM_FCS_OK,
                  "strategy %u node_budget %u: %s", s, budgets[k], err.message);
            CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK && equal_decisions(&d, &want),
                  "strategy %u node_budget %u changed the decision", s, budgets[k]);
        }
    }
    /* Sphere reads it and still refuses one below 9 x horizon. */
    odd = config;
    odd.strategy = PMSM_FCS_STRATEGY_SPHERE;
    odd.horizon = 2;
    odd.node_budget = 17;
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &odd, &err) == PMSM_FCS_ERR_PARAMETER,
          "sphere budget");
    CHECK(contains(err.message, "9 x horizon = 18"), "%s", err.message);

    /* clear ends a controller's life: the marker is gone, every call says so. */
    config.strategy = PMSM_FCS_STRATEGY_IM;
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &config, &err) == PMSM_FCS_OK, "init");
    CHECK(pmsm_fcs_controller_clear(&ctrl) == PMSM_FCS_OK, "clear");
    CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_ERR_NOT_INITIALIZED && d.fault,
          "decide after clear");
    CHECK(pmsm_fcs_controller_horizon(&ctrl, &s) == PMSM_FCS_ERR_NOT_INITIALIZED, "horizon");
    {
        /* Freed and reused memory: the bytes of a cleared controller, handed out again,
         * are not a controller (without clear they would pass the marker check). */
        unsigned char *heap = malloc(sizeof(PmsmFcsController));
        PmsmFcsController *h = (PmsmFcsController *)(void *)heap;
        CHECK(heap != NULL, "malloc");
        if (heap != NULL) {
            CHECK(pmsm_fcs_controller_init(h, &motor, &config, &err) == PMSM_FCS_OK, "init");
            CHECK(pmsm_fcs_controller_clear(h) == PMSM_FCS_OK, "clear heap");
            for (size_t i = 0; i < sizeof(PmsmFcsController); i++) {
                CHECK(heap[i] == 0, "byte %zu not cleared", i);
                if (heap[i] != 0) break;
            }
            CHECK(pmsm_fcs_decide(h, &m, &d) == PMSM_FCS_ERR_NOT_INITIALIZED, "reused");
            free(heap);
        }
    }
    CHECK(pmsm_fcs_controller_clear(&ctrl) == PMSM_FCS_OK, "clear twice");
    CHECK(pmsm_fcs_controller_clear(NULL) == PMSM_FCS_ERR_NULL, "clear NULL");
    {
        static uint64_t raw[PMSM_FCS_CONTROLLER_SIZE / 8 + 1];
        PmsmFcsController *mis = (PmsmFcsController *)(void *)((char *)raw + 1);
        CHECK(pmsm_fcs_controller_clear(mis) == PMSM_FCS_ERR_ALIGNMENT, "clear misaligned");
    }
    CHECK(pmsm_fcs_controller_init(&ctrl, &motor, &config, &err) == PMSM_FCS_OK &&
              pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK,
          "a cleared controller can be initialised again");
    pmsm_fcs_controller_clear(&ctrl);
    pmsm_fcs_controller_clear(&plain);

    /* The PI and the ESO have the same lifetime and the same clear. */
    CHECK(pmsm_fcs_speed_pi_init_bandwidth(&pi, &motor, 3e-4, 50.0, &err) == PMSM_FCS_OK,
          "pi");
    CHECK(pmsm_fcs_speed_pi_clear(&pi) == PMSM_FCS_OK, "pi clear");
    CHECK(pmsm_fcs_speed_pi_output(&pi, 1.0, 0.0, &out) == PMSM_FCS_ERR_NOT_INITIALIZED,
          "pi after clear");
    CHECK(pmsm_fcs_eso_init_paper(&eso, &motor, 3e-4, 125.7, &err) == PMSM_FCS_OK, "eso");
    CHECK(pmsm_fcs_eso_clear(&eso) == PMSM_FCS_OK, "eso clear");
    CHECK(pmsm_fcs_eso_output(&eso, 1.0, &out) == PMSM_FCS_ERR_NOT_INITIALIZED,
          "eso after clear");
    CHECK(pmsm_fcs_speed_pi_clear(NULL) == PMSM_FCS_ERR_NULL &&
              pmsm_fcs_eso_clear(NULL) == PMSM_FCS_ERR_NULL,
          "clear NULL");
    printf("lifetime: %s\n", failures == before ? "ok" : "FAILED");
}

/* -- 2. vectors --------------------------------------------------------------------- */

typedef struct {
    PmsmFcsMeasurement m;
} State;

static int read_hex(const char **p, uint64_t *out) {
    char *end;
    unsigned long long v = strtoull(*p, &end, 16);
    if (end == *p) {
        return 0;
    }
    *out = (uint64_t)v;
    *p = end;
    return 1;
}

static int read_uint(const char **p, uint32_t *out) {
    char *end;
    unsigned long v = strtoul(*p, &end, 10);
    if (end == *p) {
        return 0;
    }
    *out = (uint32_t)v;
    *p = end;
    return 1;
}

static int read_doubles(const char **p, double *x, int n) {
    for (int i = 0; i < n; i++) {
        uint64_t u;
        if (!read_hex(p, &u)) {
            return 0;
        }
        x[i] = double_of(u);
    }
    return 1;
}

static char line[4096];

/* Warm-start modes of a configuration (WARM_MODES in tests/test_capi.py). */
enum { WARM_COLD = 0, WARM_CHAIN = 1, WARM_GIVEN = 2 };

/* Reads "n x1 .. xn" (at most cap entries kept, all of them read); 0 when unreadable. */
static int read_sequence(const char **p, uint8_t *seq, uint32_t cap, uint32_t *n) {
    if (!read_uint(p, n)) {
        return 0;
    }
    for (uint32_t l = 0; l < *n; l++) {
        uint32_t u;
        if (!read_uint(p, &u)) {
            return 0;
        }
        if (l < cap) {
            seq[l] = (uint8_t)u;
        }
    }
    return *n <= cap;
}

/* One decision line of Python's: d state cost horizon ev[horizon] limited fault budget_hit
 * sequence_len sequence[sequence_len]. */
typedef struct {
    uint32_t state, horizon, limited, fault, budget_hit, sequence_len;
    uint64_t cost_bits;
    uint32_t ev[PMSM_FCS_MAX_HORIZON];
    uint8_t sequence[PMSM_FCS_MAX_HORIZON];
} Expected;

static int read_expected(const char *p, Expected *e) {
    memset(e, 0, sizeof *e);
    if (!read_uint(&p, &e->state) || !read_hex(&p, &e->cost_bits) ||
        !read_uint(&p, &e->horizon) || e->horizon > PMSM_FCS_MAX_HORIZON) {
        return 0;
    }
    for (uint32_t l = 0; l < e->horizon; l++) {
        if (!read_uint(&p, &e->ev[l])) {
            return 0;
        }
    }
    return read_uint(&p, &e->limited) && read_uint(&p, &e->fault) &&
           read_uint(&p, &e->budget_hit) &&
           read_sequence(&p, e->sequence, PMSM_FCS_MAX_HORIZON, &e->sequence_len);
}

/* Bit for bit: every field, the entries past horizon and sequence_len included (0). */
static int same_decision(const PmsmFcsDecision *d, const Expected *e) {
    return d->state == e->state && bits_of(d->cost) == e->cost_bits &&
           d->horizon == e->horizon && d->limited == (e->limited != 0) &&
           d->fault == (e->fault != 0) && d->budget_hit == (e->budget_hit != 0) &&
           memcmp(d->evaluations, e->ev, sizeof e->ev) == 0 &&
           d->sequence_len == e->sequence_len &&
           memcmp(d->sequence, e->sequence, sizeof e->sequence) == 0;
}

static void print_mismatch(const char *name, uint32_t k, const PmsmFcsDecision *d,
                           const Expected *e) {
    printf("MISMATCH %s state %u: C (%u, %016llx, %u, %u+%u+..., %d, %d, hit %d, seq %u: %u %u "
           "...) Python (%u, %016llx, %u, %u+%u+..., %u, %u, hit %u, seq %u: %u %u ...)\n",
           name, k, d->state, (unsigned long long)bits_of(d->cost), d->horizon,
           d->evaluations[0], d->evaluations[1], d->limited, d->fault, d->budget_hit,
           d->sequence_len, d->sequence[0], d->sequence[1], e->state,
           (unsigned long long)e->cost_bits, e->horizon, e->ev[0], e->ev[1], e->limited,
           e->fault, e->budget_hit, e->sequence_len, e->sequence[0], e->sequence[1]);
}

#define VECTOR_ERROR(...)                                                                  \
    do {                                                                                   \
        printf("ERROR: " __VA_ARGS__);                                                     \
        printf("\n");                                                                      \
        free(states);                                                                      \
        fclose(f);                                                                         \
        return 2;                                                                          \
    } while (0)

/* Returns 0 when the vectors were read (mismatches counted in failures), else 2. */
static int test_vectors(const char *path) {
    FILE *f = fopen(path, "r");
    State *states = NULL;
    uint32_t n_states = 0, configs = 0;
    unsigned long total = 0, mismatches = 0;
    if (f == NULL) {
        printf("ERROR: cannot open %s\n", path);
        return 2;
    }
    if (!fgets(line, sizeof line, f) || strncmp(line, "pmsm-fcs-capi-vectors 4\n", 24) != 0) {
        printf("ERROR: %s is not a vectors file (version 3)\n", path);
        fclose(f);
        return 2;
    }
    while (fgets(line, sizeof line, f)) {
        const char *p = line;
        if (strncmp(line, "states ", 7) == 0) {
            p += 7;
            if (!read_uint(&p, &n_states) || n_states == 0) {
                break;
            }
            states = calloc(n_states, sizeof *states);
            for (uint32_t k = 0; k < n_states; k++) {
                double x[6];
                if (!fgets(line, sizeof line, f) || line[0] != 's') {
                    VECTOR_ERROR("state %u missing", k);
                }
                p = line + 1;
                if (!read_doubles(&p, x, 6) || !read_uint(&p, &states[k].m.applied)) {
                    VECTOR_ERROR("state %u unreadable", k);
                }
                states[k].m.i_d = x[0];
                states[k].m.i_q = x[1];
                states[k].m.theta_e = x[2];
                states[k].m.w_e = x[3];
                states[k].m.i_d_ref = x[4];
                states[k].m.i_q_ref = x[5];
            }
        } else if (strncmp(line, "config ", 7) == 0) {
            char name[64];
            int used = 0;
            double mp[8], cf[3];
            uint32_t warm = 0;
            PmsmFcsMotorParams motor;
            PmsmFcsConfig config;
            PmsmFcsController ctrl;
            PmsmFcsError err;
            PmsmFcsDecision last;
            unsigned long bad = 0, hits = 0, warm_starts = 0;
            if (states == NULL || sscanf(line + 7, "%63s%n", name, &used) != 1) {
                VECTOR_ERROR("config before states");
            }
            p = line + 7 + used;
            pmsm_fcs_config_default(&config);
            /* motor: rs ld lq psi_f p j b vdc i_max; config: strategy horizon im_cost cost
             * node_budget beam_width relaxed_bound ts lambda_sw angle_offset; then the
             * warm-start mode */
            if (!read_doubles(&p, mp, 4) || !read_uint(&p, &motor.p) ||
                !read_doubles(&p, mp + 4, 4) || !read_uint(&p, &config.strategy) ||
                !read_uint(&p, &config.horizon) || !read_uint(&p, &config.im_cost) ||
                !read_uint(&p, &config.cost) || !read_uint(&p, &config.node_budget) ||
                !read_uint(&p, &config.beam_width) || !read_uint(&p, &config.relaxed_bound) ||
                !read_doubles(&p, cf, 3) || !read_uint(&p, &warm) || warm > WARM_GIVEN) {
                VECTOR_ERROR("config %s unreadable", name);
            }
            motor.rs = mp[0];
            motor.ld = mp[1];
            motor.lq = mp[2];
            motor.psi_f = mp[3];
            motor.j = mp[4];
            motor.b = mp[5];
            motor.vdc = mp[6];
            motor.i_max = mp[7];
            config.ts = cf[0];
            config.lambda_sw = cf[1];
            config.angle_offset = cf[2];
            if (pmsm_fcs_controller_init(&ctrl, &motor, &config, &err) != PMSM_FCS_OK) {
                printf("FAIL config %s: %s\n", name, err.message);
                failures++;
                continue;
            }
            configs++;
            memset(&last, 0, sizeof last);
            for (uint32_t k = 0; k < n_states; k++) {
                Expected e;
                PmsmFcsDecision d;
                uint8_t given[16];
                uint32_t n_given = 0;
                int rc;
                if (warm == WARM_GIVEN) {
                    if (!fgets(line, sizeof line, f) || line[0] != 'p') {
                        VECTOR_ERROR("warm start %u of %s missing", k, name);
                    }
                    p = line + 1;
                    if (!read_sequence(&p, given, sizeof given, &n_given)) {
                        VECTOR_ERROR("warm start %u of %s unreadable", k, name);
                    }
                }
                if (!fgets(line, sizeof line, f) || line[0] != 'd' ||
                    !read_expected(line + 1, &e)) {
                    VECTOR_ERROR("decision %u of %s missing or unreadable", k, name);
                }
                if (warm == WARM_COLD) {
                    rc = pmsm_fcs_decide(&ctrl, &states[k].m, &d);
                } else if (warm == WARM_CHAIN) {
                    /* As a drive runs it: the previous decision's sequence (none at first). */
                    rc = k == 0 ? pmsm_fcs_decide_warm(&ctrl, &states[k].m, NULL, 0, &d)
                                : pmsm_fcs_decide_warm(&ctrl, &states[k].m, last.sequence,
                                                       last.sequence_len, &d);
                    warm_starts += k > 0 && last.sequence_len >= 2;
                } else {
                    rc = pmsm_fcs_decide_warm(&ctrl, &states[k].m, n_given ? given : NULL,
                                              n_given, &d);
                    warm_starts += n_given >= 2;
                }
                last = d;
                total++;
                hits += d.budget_hit;
                if (rc != PMSM_FCS_OK || !same_decision(&d, &e)) {
                    bad++;
                    if (bad <= 3) {
                        print_mismatch(name, k, &d, &e);
                    }
                }
            }
            mismatches += bad;
            printf("config %s: %u decisions, %lu mismatches, %lu budget hits, %lu warm starts\n",
                   name, n_states, bad, hits, warm_starts);
        }
    }
    fclose(f);
    free(states);
    if (mismatches > 0) {
        failures++;
    }
    printf("vectors: %u configs, %lu decisions, %lu mismatches\n", configs, total, mismatches);
    return 0;
}

/* -- 3. closed loop ----------------------------------------------------------------- */

/* The paper's motor, simulated by forward Euler in dq (paper eq. 1-3) with the inverter's
 * alpha-beta voltage held over each control period (spec §2, §7). */
typedef struct {
    double i_d, i_q, w_m, theta_e;
} Plant;

static void voltage_ab(uint32_t state, double vdc, double *ua, double *ub) {
    uint32_t legs = 0;
    double sa, sb, sc;
    pmsm_fcs_state_legs(state, &legs);
    sa = (double)(legs & 1u);
    sb = (double)((legs >> 1) & 1u);
    sc = (double)((legs >> 2) & 1u);
    *ua = (2.0 / 3.0) * vdc * (sa - 0.5 * (sb + sc));
    *ub = vdc / sqrt(3.0) * (sb - sc);
}

/* One control period of ts with the state `applied` held; `held` keeps the speed. */
static void plant_period(Plant *x, const PmsmFcsMotorParams *mo, uint32_t applied, double ts,
                         double t_load, int held) {
    const int substeps = 30;
    const double h = ts / substeps;
    double ua, ub;
    voltage_ab(applied, mo->vdc, &ua, &ub);
    for (int s = 0; s < substeps; s++) {
        double c = cos(x->theta_e), sn = sin(x->theta_e);
        double ud = ua * c + ub * sn, uq = -ua * sn + ub * c;
        double w_e = mo->p * x->w_m;
        double did = (ud - mo->rs * x->i_d + w_e * mo->lq * x->i_q) / mo->ld;
        double diq = (uq - mo->rs * x->i_q - w_e * mo->ld * x->i_d - w_e * mo->psi_f) / mo->lq;
        double t_e = 1.5 * mo->p * (mo->psi_f * x->i_q + (mo->ld - mo->lq) * x->i_d * x->i_q);
        double dw = held ? 0.0 : (t_e - mo->b * x->w_m - t_load) / mo->j;
        x->i_d += h * did;
        x->i_q += h * diq;
        x->theta_e = fmod(x->theta_e + h * w_e, 2.0 * PI);
        x->w_m += h * dw;
    }
}

/* Currents at held speed (1000 rpm) after an i_q* step to 5 A: mean errors and the RMS
 * ripple over the last 20 ms. `warm`: each decision warm-started from the previous one's
 * sequence, as a drive runs sphere decoding. */
static void current_loop(uint32_t strategy, uint32_t horizon, uint32_t cost, int warm,
                         const char *name) {
    PmsmFcsMotorParams mo;
    PmsmFcsConfig cfg;
    PmsmFcsController ctrl;
    PmsmFcsError err;
    Plant x = {0.0, 0.0, 1000.0 * 2.0 * PI / 60.0, 0.0};
    uint32_t applied = 0;
    const int periods = 1000, settle = 333; /* 30 ms, 10 ms to settle */
    double sum_d = 0.0, sum_q = 0.0, sq_d = 0.0, sq_q = 0.0;
    int n = 0, faults = 0, hits = 0;
    PmsmFcsDecision d;
    pmsm_fcs_motor_paper(&mo);
    pmsm_fcs_config_default(&cfg);
    cfg.strategy = strategy;
    cfg.horizon = horizon;
    cfg.cost = cost;
    CHECK(pmsm_fcs_controller_init(&ctrl, &mo, &cfg, &err) == PMSM_FCS_OK, "%s", err.message);
    memset(&d, 0, sizeof d); /* sequence_len 0: no warm start at first */
    for (int k = 0; k < periods; k++) {
        PmsmFcsMeasurement m = {x.i_d, x.i_q, x.theta_e, mo.p * x.w_m, 0.0, 5.0, applied};
        int rc = warm ? pmsm_fcs_decide_warm(&ctrl, &m, d.sequence, d.sequence_len, &d)
                      : pmsm_fcs_decide(&ctrl, &m, &d);
        if (rc != PMSM_FCS_OK || d.fault || d.limited) {
            faults++;
        }
        hits += d.budget_hit;
        if (k >= settle) {
            double ed = x.i_d - 0.0, eq = x.i_q - 5.0;
            sum_d += ed;
            sum_q += eq;
            sq_d += ed * ed;
            sq_q += eq * eq;
            n++;
        }
        plant_period(&x, &mo, applied, cfg.ts, 0.0, 1);
        applied = d.state;
    }
    printf("closed loop %s: i_d error mean %.3f rms %.3f A, i_q error mean %.3f rms %.3f A "
           "(%d budget hits)\n",
           name, sum_d / n, sqrt(sq_d / n), sum_q / n, sqrt(sq_q / n), hits);
    CHECK(faults == 0, "%s: %d faults", name, faults);
    /* Tracking: offsets under a twentieth of the 5 A step, RMS ripple under a tenth. */
    CHECK(fabs(sum_d / n) < 0.25 && fabs(sum_q / n) < 0.25, "%s mean errors", name);
    CHECK(sqrt(sq_d / n) < 0.5 && sqrt(sq_q / n) < 0.5, "%s ripple", name);
}

/* Speed from rest to 500 rpm with IM-2, the speed loop every 10 periods (PI or ESO), a
 * 2 N m load step at 0.15 s; the speed must reach and hold its reference. */
static void speed_loop(int use_eso) {
    PmsmFcsMotorParams mo;
    PmsmFcsConfig cfg;
    PmsmFcsController ctrl;
    PmsmFcsSpeedPi pi;
    PmsmFcsEso eso;
    PmsmFcsError err;
    Plant x = {0.0, 0.0, 0.0, 0.0};
    uint32_t applied = 0;
    const double w_ref = 500.0 * 2.0 * PI / 60.0, ts_speed = 10 * 30e-6;
    const int periods = 10000; /* 0.3 s */
    double i_q_ref = 0.0, worst_late = 0.0, sum_iq_err = 0.0;
    int n_iq = 0;
    pmsm_fcs_motor_paper(&mo);
    pmsm_fcs_config_default(&cfg);
    CHECK(pmsm_fcs_controller_init(&ctrl, &mo, &cfg, &err) == PMSM_FCS_OK, "%s", err.message);
    if (use_eso) {
        /* Observer poles at -5 alpha (the README's fast observer), alpha = 40 rad/s. */
        CHECK(pmsm_fcs_eso_init_bandwidth(&eso, &mo, ts_speed, 200.0, 40.0, &err) ==
                  PMSM_FCS_OK,
              "%s", err.message);
    } else {
        CHECK(pmsm_fcs_speed_pi_init_bandwidth(&pi, &mo, ts_speed, 40.0, &err) == PMSM_FCS_OK,
              "%s", err.message);
    }
    for (int k = 0; k < periods; k++) {
        double t = k * cfg.ts;
        PmsmFcsDecision d;
        if (k % 10 == 0) {
            if (use_eso) {
                pmsm_fcs_eso_output(&eso, w_ref, &i_q_ref);
                pmsm_fcs_eso_update(&eso, x.w_m, i_q_ref);
            } else {
                pmsm_fcs_speed_pi_output(&pi, w_ref, x.w_m, &i_q_ref);
                pmsm_fcs_speed_pi_update(&pi, w_ref, x.w_m, i_q_ref);
            }
        }
        {
            PmsmFcsMeasurement m = {x.i_d,   x.i_q,   x.theta_e, mo.p * x.w_m,
                                    0.0,     i_q_ref, applied};
            CHECK(pmsm_fcs_decide(&ctrl, &m, &d) == PMSM_FCS_OK, "decide");
        }
        /* The current follows its reference (away from the limit) all along. */
        if (fabs(i_q_ref) < 0.9 * mo.i_max && k > 100) {
            sum_iq_err += fabs(x.i_q - i_q_ref);
            n_iq++;
        }
        if (t > 0.25) {
            double e = fabs(x.w_m - w_ref);
            worst_late = e > worst_late ? e : worst_late;
        }
        plant_period(&x, &mo, applied, cfg.ts, t >= 0.15 ? 2.0 : 0.0, 0);
        applied = d.state;
    }
    printf("closed loop speed (%s): speed %.2f rad/s (reference %.2f), worst error after "
           "0.25 s %.3f rad/s; mean |i_q - i_q*| %.3f A over %d periods\n",
           use_eso ? "ESO" : "PI", x.w_m, w_ref, worst_late, sum_iq_err / n_iq, n_iq);
    CHECK(worst_late < 1.0, "speed error %g rad/s", worst_late);
    CHECK(n_iq > 1000 && sum_iq_err / n_iq < 0.5, "i_q tracking %g", sum_iq_err / n_iq);
}

int main(int argc, char **argv) {
    int rc;
    if (argc != 2) {
        fprintf(stderr, "usage: %s VECTORS\n", argv[0]);
        return 2;
    }
    printf("pmsm-fcs C API %s (ABI %u)\n", pmsm_fcs_version(), pmsm_fcs_abi_version());
    test_errors();
    test_lifetime();
    rc = test_vectors(argv[1]);
    if (rc != 0) {
        printf("RESULT: ERROR\n");
        return rc;
    }
    current_loop(PMSM_FCS_STRATEGY_SINGLE, 1, PMSM_FCS_COST_L1, 0, "single");
    current_loop(PMSM_FCS_STRATEGY_IM, 2, PMSM_FCS_COST_L1, 0, "im-2");
    current_loop(PMSM_FCS_STRATEGY_FULL, 2, PMSM_FCS_COST_L1, 0, "full-2");
    current_loop(PMSM_FCS_STRATEGY_BNB, 3, PMSM_FCS_COST_L1, 0, "bnb-3");
    current_loop(PMSM_FCS_STRATEGY_BNB, 3, PMSM_FCS_COST_L2, 0, "bnb-3-l2");
    current_loop(PMSM_FCS_STRATEGY_SPHERE, 5, PMSM_FCS_COST_L1, 1, "sphere-5-warm");
    current_loop(PMSM_FCS_STRATEGY_SPHERE, 10, PMSM_FCS_COST_L2, 1, "sphere-10-l2-warm");
    speed_loop(0);
    speed_loop(1);
    printf("RESULT: %s (%d failed checks)\n", failures == 0 ? "PASS" : "FAIL", failures);
    return failures == 0 ? 0 : 1;
}
