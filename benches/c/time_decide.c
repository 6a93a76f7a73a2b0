/*
 * Times pmsm_fcs_decide from C, for `pmsm-fcs bench --capi` (python/pmsm_fcs/bench/capi.py).
 *
 *   time_decide STATES STRATEGY HORIZON COST DECISIONS WARMUP CLOCK_SAMPLES LATENCY_OUT
 *               CLOCK_OUT
 *
 * STATES: rows of seven float64 (i_d, i_q, theta_e, w_e, i_d*, i_q*, applied), cycled with
 * one index through the warm-up, the timed calls and the batch (the in-core bench's order).
 * Sphere decoding (STRATEGY 4) is warm-started from the previous decision's sequence
 * (pmsm_fcs_decide_warm), as a drive runs it; the others call pmsm_fcs_decide.
 * Writes each timed call's latency [ns] (int64) to LATENCY_OUT, CLOCK_SAMPLES back-to-back
 * clock pairs [ns] to CLOCK_OUT, and one JSON line to stdout: the decisions, the time of the
 * same number of decisions back to back (no clock inside the loop), and over the timed
 * calls the evaluations per level and the budget hits.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "pmsm_fcs.h"

static int64_t now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* One decision; for sphere decoding warm-started from `d`, the previous one (previous is
 * read before d is written). */
static void decide(const PmsmFcsController *ctrl, const PmsmFcsMeasurement *m, int warm,
                   PmsmFcsDecision *d) {
    if (warm) {
        pmsm_fcs_decide_warm(ctrl, m, d->sequence, d->sequence_len, d);
    } else {
        pmsm_fcs_decide(ctrl, m, d);
    }
}

static int die(const char *what) {
    fprintf(stderr, "time_decide: %s\n", what);
    return 2;
}

int main(int argc, char **argv) {
    PmsmFcsMotorParams motor;
    PmsmFcsConfig config;
    PmsmFcsController ctrl;
    PmsmFcsError err;
    PmsmFcsDecision d;
    PmsmFcsMeasurement *m;
    int64_t *lat, *clk, t0, batch;
    long n, decisions, warmup, samples, k, next = 0;
    uint64_t evaluations[PMSM_FCS_MAX_HORIZON] = {0}, budget_hits = 0, sink = 0;
    int warm;
    FILE *f;
    double row[7];
    if (argc != 10) {
        return die("usage: STATES STRATEGY HORIZON COST DECISIONS WARMUP CLOCK_SAMPLES LAT "
                   "CLOCK");
    }
    decisions = atol(argv[5]);
    warmup = atol(argv[6]);
    samples = atol(argv[7]);
    if (decisions < 1 || warmup < 0 || samples < 1) {
        return die("DECISIONS and CLOCK_SAMPLES must be >= 1, WARMUP >= 0");
    }
    f = fopen(argv[1], "rb");
    if (f == NULL) {
        return die("cannot open STATES");
    }
    fseek(f, 0, SEEK_END);
    n = ftell(f) / (long)sizeof row;
    fseek(f, 0, SEEK_SET);
    if (n < 1) {
        return die("STATES is empty");
    }
    m = malloc((size_t)n * sizeof *m);
    lat = malloc((size_t)decisions * sizeof *lat);
    clk = malloc((size_t)samples * sizeof *clk);
    if (m == NULL || lat == NULL || clk == NULL) {
        return die("out of memory");
    }
    for (k = 0; k < n; k++) {
        if (fread(row, sizeof row, 1, f) != 1) {
            return die("short read of STATES");
        }
        m[k].i_d = row[0];
        m[k].i_q = row[1];
        m[k].theta_e = row[2];
        m[k].w_e = row[3];
        m[k].i_d_ref = row[4];
        m[k].i_q_ref = row[5];
        m[k].applied = (uint32_t)row[6];
    }
    fclose(f);

    pmsm_fcs_motor_paper(&motor);
    pmsm_fcs_config_default(&config);
    config.strategy = (uint32_t)atol(argv[2]);
    config.horizon = (uint32_t)atol(argv[3]);
    config.cost = (uint32_t)atol(argv[4]);
    if (pmsm_fcs_controller_init(&ctrl, &motor, &config, &err) != PMSM_FCS_OK) {
        return die(err.message);
    }
    warm = config.strategy == PMSM_FCS_STRATEGY_SPHERE;
    memset(&d, 0, sizeof d); /* sequence_len 0: no warm start at first */
    for (k = 0; k < warmup; k++) {
        decide(&ctrl, &m[next], warm, &d);
        next = next + 1 == n ? 0 : next + 1;
        sink += d.state;
    }
    for (k = 0; k < samples; k++) {
        int64_t a = now_ns();
        int64_t b = now_ns();
        clk[k] = b - a;
    }
    for (k = 0; k < decisions; k++) {
        const PmsmFcsMeasurement *mk = &m[next];
        int64_t a, b;
        next = next + 1 == n ? 0 : next + 1;
        a = now_ns();
        decide(&ctrl, mk, warm, &d);
        b = now_ns();
        lat[k] = b - a;
        for (uint32_t l = 0; l < d.horizon; l++) {
            evaluations[l] += d.evaluations[l];
        }
        budget_hits += d.budget_hit;
    }
    t0 = now_ns();
    for (k = 0; k < decisions; k++) {
        decide(&ctrl, &m[next], warm, &d);
        next = next + 1 == n ? 0 : next + 1;
        sink += d.state;
    }
    batch = now_ns() - t0;

    f = fopen(argv[8], "wb");
    if (f == NULL || fwrite(lat, sizeof *lat, (size_t)decisions, f) != (size_t)decisions) {
        return die("cannot write LATENCY_OUT");
    }
    fclose(f);
    f = fopen(argv[9], "wb");
    if (f == NULL || fwrite(clk, sizeof *clk, (size_t)samples, f) != (size_t)samples) {
        return die("cannot write CLOCK_OUT");
    }
    fclose(f);
    printf("{\"decisions\": %ld, \"batch_ns\": %lld, \"evaluations\": [", decisions,
           (long long)batch);
    for (int l = 0; l < PMSM_FCS_MAX_HORIZON; l++) {
        printf("%s%llu", l ? ", " : "", (unsigned long long)evaluations[l]);
    }
    printf("], \"budget_hits\": %llu, \"sink\": %llu}\n", (unsigned long long)budget_hits,
           (unsigned long long)sink);
    free(m);
    free(lat);
    free(clk);
    return 0;
}
