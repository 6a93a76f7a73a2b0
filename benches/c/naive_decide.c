/*
 * A naive C baseline of the controller, for `pmsm-fcs bench --capi`
 * (python/pmsm_fcs/bench/capi.py): the strategies single, full-N (N = 1..4) and im-N
 * (N = 2..4) with the L1 cost, written the way a drive engineer writes them first: loops
 * over the eight states (nested, one loop per horizon step), fabs, the platform's sin and
 * cos, no hand SIMD, no pruning, no tables beyond the state voltages. It does not
 * link the core: it is a second implementation of spec §2-§5, so that the core's speed can
 * be measured against plain C side by side, and its decisions checked against the core's.
 *
 *   naive_decide STATES STRATEGY HORIZON DECISIONS WARMUP REPEATS DECISIONS_OUT
 *                RS LD LQ PSI_F VDC I_MAX TS
 *
 * STATES: rows of seven float64 (i_d, i_q, theta_e, w_e, i_d*, i_q*, applied), as
 * benches/c/time_decide.c reads them. STRATEGY: the C API's codes (0 single, 1 full, 2 im);
 * other codes are not implemented (exit 3). The motor and the sample time are arguments
 * (decimal doubles that round-trip), so the baseline controls the bench's motor.
 *
 * 1. One untimed pass over every row in order: each row's decision (state, cost) goes to
 *    DECISIONS_OUT (two float64 per row), for the agreement check against the core.
 * 2. WARMUP decisions from row 0, then REPEATS batches of DECISIONS decisions back to back
 *    (one clock read before and after each batch), each batch starting at row
 *    (WARMUP + DECISIONS) mod n: where the in-core bench and time_decide.c start their
 *    batch (after their warm-up and their timed single calls), so every batch walks the
 *    same states in the same order as theirs.
 * Prints one JSON line: the rows, the decisions, each batch's time [ns], and over the pass
 * the evaluations per level summed (counted where they are made: 8 per expanded node, so
 * 8, 8+64, 8+16, ... per decision when nothing is pruned) and the limited and fault
 * decisions.
 *
 * Where the arithmetic differs from the core (so a near tie could, in principle, go the
 * other way; the bench counts every disagreement):
 * - sin and cos are the platform's (libm), one pair for theta_e(k) and one per horizon step
 *   at theta_e(k) + n w_e Ts; the core has its own fdlibm-derived sin_cos and reaches the
 *   steps by successive rotations (the same angles, other roundings; the sum rounds at the
 *   ulp of theta_e, so for a huge |theta_e| the angles move apart by as much);
 * - eq. 4-5 are written as the spec writes them, left to right, G u_d with
 *   u_d = u_a c + u_b s (the core folds G into the state voltages, (G u_a) c + (G u_b) s,
 *   and adds that to the free response, whose q axis subtracts psi_f H w_e first);
 * - no saturation of overflowing feasible costs (spec §4: only for references near the
 *   largest double), and the limit fallback's norms are not rescaled (only subnormal or
 *   huge currents need that).
 * Compile with -ffp-contract=off: no fused multiply-add, as in the core (Rust never
 * contracts), so the remaining differences are the ones above.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N_STATES 8
#define MAX_HORIZON 4

/* Leg states (Sa, Sb, Sc) in the order of spec §2: V0 000, V1 100, V2 110, V3 010, V4 011,
 * V5 001, V6 101, V7 111. */
static const int LEGS[N_STATES][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                      {0, 1, 1}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}};

typedef struct {
    double rs, ld, lq, psi_f, vdc, i_max, ts;
} Motor;

/* The controller: the constants of eq. 4-5 and the state voltages (spec §2). */
typedef struct {
    double a_d, a_q; /* 1 - Rs G, 1 - Rs H */
    double g, h;     /* G = Ts/Ld, H = Ts/Lq */
    double lq_g;     /* Lq G */
    double ld_h;     /* Ld H */
    double psi_h;    /* psi_f H */
    double ts, i_max;
    double u_a[N_STATES], u_b[N_STATES];
    int transitions[N_STATES][N_STATES];
    int strategy, horizon;
} Naive;

typedef struct {
    double i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref;
    int applied;
} Meas;

typedef struct {
    int state;
    double cost;
    int evaluations[MAX_HORIZON];
    int limited, fault;
} Decision;

/* What one decision needs at every node: speed, references, the rotation of each step. */
typedef struct {
    const Naive *c;
    double w_e, i_d_ref, i_q_ref;
    double cos_n[MAX_HORIZON], sin_n[MAX_HORIZON];
    int *evaluations;
} Step;

static void naive_init(Naive *c, const Motor *m, int strategy, int horizon) {
    c->g = m->ts / m->ld;
    c->h = m->ts / m->lq;
    c->a_d = 1.0 - m->rs * c->g;
    c->a_q = 1.0 - m->rs * c->h;
    c->lq_g = m->lq * c->g;
    c->ld_h = m->ld * c->h;
    c->psi_h = m->psi_f * c->h;
    c->ts = m->ts;
    c->i_max = m->i_max;
    for (int j = 0; j < N_STATES; j++) {
        double sa = LEGS[j][0], sb = LEGS[j][1], sc = LEGS[j][2];
        c->u_a[j] = (2.0 / 3.0) * m->vdc * (sa - (sb + sc) * 0.5);
        c->u_b[j] = m->vdc / sqrt(3.0) * (sb - sc);
        for (int k = 0; k < N_STATES; k++) {
            c->transitions[j][k] = 0;
            for (int leg = 0; leg < 3; leg++) {
                c->transitions[j][k] += LEGS[j][leg] != LEGS[k][leg];
            }
        }
    }
    c->strategy = strategy;
    c->horizon = horizon;
}

/* Eq. 4-5 (spec §3): one forward-Euler step from (i_d, i_q) under state j, its voltage
 * rotated into dq at the angle of cosine c, sine s (Park). */
static void predict(const Naive *k, double w_e, double i_d, double i_q, int j, double c,
                    double s, double *i_d_next, double *i_q_next) {
    double u_d = k->u_a[j] * c + k->u_b[j] * s;
    double u_q = k->u_b[j] * c - k->u_a[j] * s;
    *i_d_next = k->a_d * i_d + k->lq_g * w_e * i_q + k->g * u_d;
    *i_q_next = -k->ld_h * w_e * i_d + k->a_q * i_q + k->h * u_q - k->psi_h * w_e;
}

/* Eq. 8-9 (spec §4): |e_d| + |e_q|, +inf beyond the limit (a NaN breaks it too). */
static double cost_l1(const Step *st, double i_d, double i_q) {
    if (!(fabs(i_d) <= st->c->i_max && fabs(i_q) <= st->c->i_max)) {
        return INFINITY;
    }
    return fabs(st->i_d_ref - i_d) + fabs(st->i_q_ref - i_q);
}

/* The order of spec §4: lower cost, then fewer leg transitions from the parent, then the
 * lower index. True when candidate a comes before candidate b. */
static int precedes(const Naive *c, int parent, double cost_a, int a, double cost_b, int b) {
    if (cost_a != cost_b) {
        return cost_a < cost_b;
    }
    if (c->transitions[parent][a] != c->transitions[parent][b]) {
        return c->transitions[parent][a] < c->transitions[parent][b];
    }
    return a < b;
}

static int same_voltage(int a, int b) {
    return a == b || ((a == 0 || a == 7) && (b == 0 || b == 7));
}

/* The first of the eight in the order of spec §4, skipping the states that apply the
 * voltage of `skip` (-1: none). */
static int best_of(const Naive *c, const double g[N_STATES], int parent, int skip) {
    int best = -1;
    for (int j = 0; j < N_STATES; j++) {
        if (skip >= 0 && same_voltage(j, skip)) {
            continue;
        }
        if (best < 0 || precedes(c, parent, g[j], j, g[best], best)) {
            best = j;
        }
    }
    return best;
}

/* The eight children of a node at horizon step `level` (1-based): predictions and costs.
 * `inline`: without it GCC 12 at -O3 stops inlining it once the full enumeration calls it
 * at every level, and single and IM slow down by a quarter to a half (measured). */
static inline void expand(const Step *st, double i_d, double i_q, int level,
                          double id_out[N_STATES], double iq_out[N_STATES], double g[N_STATES]) {
    for (int j = 0; j < N_STATES; j++) {
        predict(st->c, st->w_e, i_d, i_q, j, st->cos_n[level - 1], st->sin_n[level - 1],
                &id_out[j], &iq_out[j]);
        g[j] = cost_l1(st, id_out[j], iq_out[j]);
    }
    st->evaluations[level - 1] += N_STATES;
}

/* Full enumeration (eq. 12): for each level-1 candidate a, the smallest sum over all its
 * continuations, one nested loop per horizon step (each node's eight children expanded
 * at once, then visited), the sums formed from level 1 onward ((g1 + g2) + g3) + g4. */
static void full_values(const Step *st, const double id1[N_STATES], const double iq1[N_STATES],
                        const double g1[N_STATES], double value[N_STATES]) {
    int horizon = st->c->horizon;
    for (int a = 0; a < N_STATES; a++) {
        double id2[N_STATES], iq2[N_STATES], g2[N_STATES];
        double best = INFINITY;
        if (horizon == 1) {
            value[a] = g1[a];
            continue;
        }
        expand(st, id1[a], iq1[a], 2, id2, iq2, g2);
        for (int b = 0; b < N_STATES; b++) {
            double id3[N_STATES], iq3[N_STATES], g3[N_STATES];
            if (horizon == 2) {
                double total = g1[a] + g2[b];
                if (total < best) {
                    best = total;
                }
                continue;
            }
            expand(st, id2[b], iq2[b], 3, id3, iq3, g3);
            for (int c = 0; c < N_STATES; c++) {
                double id4[N_STATES], iq4[N_STATES], g4[N_STATES];
                if (horizon == 3) {
                    double total = (g1[a] + g2[b]) + g3[c];
                    if (total < best) {
                        best = total;
                    }
                    continue;
                }
                expand(st, id3[c], iq3[c], 4, id4, iq4, g4);
                for (int e = 0; e < N_STATES; e++) {
                    double total = ((g1[a] + g2[b]) + g3[c]) + g4[e];
                    if (total < best) {
                        best = total;
                    }
                }
            }
        }
        value[a] = best;
    }
}

/* The IM search (eq. 14-21, spec §5): keep the best and second best per node, decide on
 * the last level's stage costs; returns the chosen level-1 state and its branch minimum. */
static int decide_im(const Step *st, const double g1[N_STATES], const double id1[N_STATES],
                     const double iq1[N_STATES], int applied, double *cost) {
    /* Kept nodes of the current level: current, state, branch, feasible so far. */
    double n_id[1 << MAX_HORIZON], n_iq[1 << MAX_HORIZON];
    int n_state[1 << MAX_HORIZON], n_branch[1 << MAX_HORIZON], n_ok[1 << MAX_HORIZON];
    double branch_min[2] = {INFINITY, INFINITY};
    int kept[2], count = 0;
    kept[0] = best_of(st->c, g1, applied, -1);
    kept[1] = best_of(st->c, g1, applied, kept[0]);
    for (int b = 0; b < 2; b++) {
        n_id[count] = id1[kept[b]];
        n_iq[count] = iq1[kept[b]];
        n_state[count] = kept[b];
        n_branch[count] = b;
        n_ok[count] = g1[kept[b]] != INFINITY;
        count++;
    }
    for (int level = 2; level <= st->c->horizon; level++) {
        double x_id[1 << MAX_HORIZON], x_iq[1 << MAX_HORIZON];
        int x_state[1 << MAX_HORIZON], x_branch[1 << MAX_HORIZON], x_ok[1 << MAX_HORIZON];
        int next = 0;
        for (int n = 0; n < count; n++) {
            double id_c[N_STATES], iq_c[N_STATES], g[N_STATES];
            expand(st, n_id[n], n_iq[n], level, id_c, iq_c, g);
            if (level == st->c->horizon) {
                /* The terminal cost: the last level's stage costs, +inf on a path that
                 * broke the limit. */
                for (int j = 0; j < N_STATES; j++) {
                    double v = n_ok[n] ? g[j] : INFINITY;
                    if (v < branch_min[n_branch[n]]) {
                        branch_min[n_branch[n]] = v;
                    }
                }
            } else {
                int first = best_of(st->c, g, n_state[n], -1);
                int second = best_of(st->c, g, n_state[n], first);
                int two[2] = {first, second};
                for (int b = 0; b < 2; b++) {
                    x_id[next] = id_c[two[b]];
                    x_iq[next] = iq_c[two[b]];
                    x_state[next] = two[b];
                    x_branch[next] = n_branch[n];
                    x_ok[next] = n_ok[n] && g[two[b]] != INFINITY;
                    next++;
                }
            }
        }
        for (int n = 0; n < next; n++) {
            n_id[n] = x_id[n];
            n_iq[n] = x_iq[n];
            n_state[n] = x_state[n];
            n_branch[n] = x_branch[n];
            n_ok[n] = x_ok[n];
        }
        count = next;
    }
    /* Ties go to the branch of the level-1 best. */
    if (branch_min[0] <= branch_min[1]) {
        *cost = branch_min[0];
        return kept[0];
    }
    *cost = branch_min[1];
    return kept[1];
}

/* One decision (spec §3-5). */
static void naive_decide(const Naive *c, const Meas *m, Decision *d) {
    double id1[N_STATES], iq1[N_STATES], g1[N_STATES];
    double i_d, i_q, cos_t, sin_t;
    Step st;
    for (int l = 0; l < MAX_HORIZON; l++) {
        d->evaluations[l] = 0;
    }
    d->limited = 0;
    d->fault = 0;
    if (!(isfinite(m->i_d) && isfinite(m->i_q) && isfinite(m->theta_e) && isfinite(m->w_e) &&
          isfinite(m->i_d_ref) && isfinite(m->i_q_ref))) {
        /* The zero vector with the fewer transitions from u(k), nothing evaluated. */
        d->state = c->transitions[m->applied][0] <= c->transitions[m->applied][7] ? 0 : 7;
        d->cost = INFINITY;
        d->fault = 1;
        return;
    }
    st.c = c;
    st.w_e = m->w_e;
    st.i_d_ref = m->i_d_ref;
    st.i_q_ref = m->i_q_ref;
    st.evaluations = d->evaluations;
    /* Step n = 1..N is rotated by theta_e(k) + n w_e Ts (spec §3). */
    for (int n = 0; n < c->horizon; n++) {
        double angle = m->theta_e + (n + 1) * m->w_e * c->ts;
        st.cos_n[n] = cos(angle);
        st.sin_n[n] = sin(angle);
    }
    /* Delay compensation: i(k+1) under u(k), rotated by theta_e(k); not an evaluation. */
    cos_t = cos(m->theta_e);
    sin_t = sin(m->theta_e);
    predict(c, m->w_e, m->i_d, m->i_q, m->applied, cos_t, sin_t, &i_d, &i_q);
    expand(&st, i_d, i_q, 1, id1, iq1, g1);
    if (c->strategy == 2) {
        d->state = decide_im(&st, g1, id1, iq1, m->applied, &d->cost);
    } else {
        /* single, or full-N: a level-1 candidate's value is the best over its
         * continuations (spec §4). */
        double value[N_STATES];
        full_values(&st, id1, iq1, g1, value);
        d->state = best_of(c, value, m->applied, -1);
        d->cost = value[d->state];
    }
    if (d->cost == INFINITY) {
        /* Every candidate breaks the limit: the level-1 state with the smallest
         * predicted |i|^2 (spec §4), in the same order. */
        double norm[N_STATES];
        for (int j = 0; j < N_STATES; j++) {
            norm[j] = isfinite(id1[j]) && isfinite(iq1[j]) ? id1[j] * id1[j] + iq1[j] * iq1[j]
                                                           : INFINITY;
        }
        d->state = best_of(c, norm, m->applied, -1);
        d->limited = 1;
    }
}

static int64_t now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int die(int code, const char *what) {
    fprintf(stderr, "naive_decide: %s\n", what);
    return code;
}

int main(int argc, char **argv) {
    Motor motor;
    Naive ctrl;
    Decision d;
    Meas *m;
    FILE *f;
    double row[7];
    long n, decisions, warmup, repeats, k, next = 0, start;
    long limited = 0, fault = 0, evaluations[MAX_HORIZON] = {0};
    int strategy, horizon;
    uint64_t sink = 0;
    int64_t *batch;
    if (argc != 15) {
        return die(2, "usage: STATES STRATEGY HORIZON DECISIONS WARMUP REPEATS DECISIONS_OUT "
                      "RS LD LQ PSI_F VDC I_MAX TS");
    }
    strategy = atoi(argv[2]);
    horizon = atoi(argv[3]);
    decisions = atol(argv[4]);
    warmup = atol(argv[5]);
    repeats = atol(argv[6]);
    if (strategy == 0) {
        horizon = 1;
    }
    if (!((strategy == 0) || (strategy == 1 && horizon >= 1 && horizon <= 4) ||
          (strategy == 2 && horizon >= 2 && horizon <= 4))) {
        return die(3, "STRATEGY HORIZON not implemented: single (0), full (1) with horizon "
                      "1 to 4, im (2) with horizon 2 to 4");
    }
    if (decisions < 1 || warmup < 0 || repeats < 1) {
        return die(2, "DECISIONS and REPEATS must be >= 1, WARMUP >= 0");
    }
    motor.rs = strtod(argv[8], NULL);
    motor.ld = strtod(argv[9], NULL);
    motor.lq = strtod(argv[10], NULL);
    motor.psi_f = strtod(argv[11], NULL);
    motor.vdc = strtod(argv[12], NULL);
    motor.i_max = strtod(argv[13], NULL);
    motor.ts = strtod(argv[14], NULL);
    if (!(motor.ld > 0 && motor.lq > 0 && motor.ts > 0 && motor.i_max > 0 && motor.vdc > 0)) {
        return die(2, "LD, LQ, VDC, I_MAX and TS must be > 0");
    }
    naive_init(&ctrl, &motor, strategy, horizon);

    f = fopen(argv[1], "rb");
    if (f == NULL) {
        return die(2, "cannot open STATES");
    }
    fseek(f, 0, SEEK_END);
    n = ftell(f) / (long)sizeof row;
    fseek(f, 0, SEEK_SET);
    if (n < 1) {
        return die(2, "STATES is empty");
    }
    m = malloc((size_t)n * sizeof *m);
    batch = malloc((size_t)repeats * sizeof *batch);
    if (m == NULL || batch == NULL) {
        return die(2, "out of memory");
    }
    for (k = 0; k < n; k++) {
        if (fread(row, sizeof row, 1, f) != 1) {
            return die(2, "short read of STATES");
        }
        m[k].i_d = row[0];
        m[k].i_q = row[1];
        m[k].theta_e = row[2];
        m[k].w_e = row[3];
        m[k].i_d_ref = row[4];
        m[k].i_q_ref = row[5];
        m[k].applied = (int)row[6];
        if (!(row[6] >= 0 && row[6] <= 7)) {
            return die(2, "an applied state is outside 0..7");
        }
    }
    fclose(f);

    /* 1. Every row's decision, in order, for the agreement check. */
    f = fopen(argv[7], "wb");
    if (f == NULL) {
        return die(2, "cannot open DECISIONS_OUT");
    }
    for (k = 0; k < n; k++) {
        double out[2];
        naive_decide(&ctrl, &m[k], &d);
        out[0] = d.state;
        out[1] = d.cost;
        limited += d.limited;
        fault += d.fault;
        if (fwrite(out, sizeof out, 1, f) != 1) {
            return die(2, "cannot write DECISIONS_OUT");
        }
        for (int l = 0; l < MAX_HORIZON; l++) {
            evaluations[l] += d.evaluations[l];
        }
    }
    fclose(f);

    /* 2. Warm-up, then the batches, each from the row where the in-core batch starts. */
    for (k = 0; k < warmup; k++) {
        naive_decide(&ctrl, &m[next], &d);
        next = next + 1 == n ? 0 : next + 1;
        sink += (uint64_t)d.state;
    }
    start = (long)(((uint64_t)warmup + (uint64_t)decisions) % (uint64_t)n);
    for (long r = 0; r < repeats; r++) {
        int64_t t0;
        next = start;
        t0 = now_ns();
        for (k = 0; k < decisions; k++) {
            naive_decide(&ctrl, &m[next], &d);
            next = next + 1 == n ? 0 : next + 1;
            sink += (uint64_t)d.state;
        }
        batch[r] = now_ns() - t0;
    }

    printf("{\"rows\": %ld, \"decisions\": %ld, \"warmup\": %ld, \"batch_ns\": [", n, decisions,
           warmup);
    for (long r = 0; r < repeats; r++) {
        printf("%s%lld", r ? ", " : "", (long long)batch[r]);
    }
    printf("], \"evaluations\": [");
    for (int l = 0; l < horizon; l++) {
        printf("%s%ld", l ? ", " : "", evaluations[l]);
    }
    printf("], \"limited\": %ld, \"fault\": %ld, \"sink\": %llu}\n", limited, fault,
           (unsigned long long)sink);
    free(m);
    free(batch);
    return 0;
}
