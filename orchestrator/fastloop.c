/* The master's time loop of the explicit schemes (Jacobi, Gauss-Seidel) in C.
 *
 * orchestrator/fastloop.py compiles this once (cached), fills the structs below with the
 * master's own arrays and ctypes buffers and the FMUs' fmi2 function pointers, and calls
 * fastloop_run() for chunks of steps.  Each step is orchestrator/stepping.py's
 * _Stepping._step_explicit and master.py's _simulate, operation for operation: the same
 * FMI calls in the same order with the same arguments, the same products and sums in the
 * same order (stepping._combine: out = a0 w0, then out += a_k w_k), the same copies.
 * Built with -ffp-contract=off (no FMA contraction), so every double is the one numpy
 * computes: results are bit-identical to the Python loop's.
 *
 * A failure stops the chunk at once and is reported in the loop struct (the unit, the
 * call, the status, the step); the master then raises its own errors from there.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

typedef int (*set_real_t)(void *, const unsigned int *, size_t, const double *);
typedef int (*get_real_t)(void *, const unsigned int *, size_t, double *);
typedef int (*get_int_t)(void *, const unsigned int *, size_t, int *);
typedef int (*do_step_t)(void *, double, double, int);

/* the calls, as reported in loop_t.fail_call */
enum { CALL_SET_REAL = 0, CALL_DO_STEP, CALL_GET_REAL, CALL_GET_INTEGER, CALL_GET_BOOLEAN };
/* what fastloop_run returns */
enum { DONE = 0, FMI_FAILED = 1, DIVERGED = 2 };

typedef struct {                 /* one FMU (orchestrator.units._Unit) */
    void *component;
    set_real_t set_real;
    get_real_t get_real;
    get_int_t get_integer;
    get_int_t get_boolean;
    do_step_t do_step;
    int64_t n_in;                /* inputs: value references, values, interface slots */
    const unsigned int *in_vr;
    double *in_val;
    const int64_t *in_src;
    int64_t end_mode;            /* input_mode "end": takes W_end, else W_mean */
    int64_t n_out, n_if_out;     /* outputs (interface values first) */
    const unsigned int *out_vr;
    double *out_val;
    int64_t if_start;            /* its interface values: Y[if_start : if_start + n_if_out] */
    int64_t end_fresh, mean_fresh;   /* Gauss-Seidel: a later unit takes its new values */
    int64_t c0, c1, c2, c3;      /* record columns: Real [c0, c1), Integer, Boolean */
    const int64_t *rec_real_pos;
    int64_t n_ri, n_rb;
    const unsigned int *ri_vr;
    int *ri_val;
    const unsigned int *rb_vr;
    int *rb_val;
} unit_t;

typedef struct {
    int64_t n_units;
    unit_t *units;               /* in the system's order (Jacobi reads them so) */
    const int64_t *sequence;     /* stepping order, indices into units */
    int64_t gauss_seidel;
    int64_t n_if;
    double *U_hist;              /* (3, n_if): u_n, u_n-1, u_n-2 */
    double *Y, *W_mean, *W_end, *scratch;
    const double *mean_weights;  /* (3, 3), row p: stepping.MEAN_WEIGHTS[p], zero padded */
    const double *end_weights;   /* (3, 3): END_WEIGHTS */
    const double *follower_weights;  /* (2,): FOLLOWER_MEAN_WEIGHTS[1] */
    int64_t p_max, pred_mean, pred_end;
    double t0, h;
    int64_t n_steps, every;
    double bound;
    double *rec;                 /* (n_rows, n_cols) */
    int64_t n_cols;
    double *rec_time;
    int64_t *rec_iter;
    double *rec_res;
    int64_t row;                 /* next record row (in and out) */
    /* out */
    int64_t recording, fail_unit, fail_call, fail_status, fail_step;
} loop_t;

/* stepping._combine: out = a0 w0; out += a_k w_k (k < n_w) */
static void combine(double *out, const double *w, int64_t n_w, const double *a0,
                    int64_t stride, int64_t n)
{
    int64_t i, k;
    for (i = 0; i < n; i++)
        out[i] = a0[i] * w[0];
    for (k = 1; k < n_w; k++) {
        const double *a = a0 + k * stride;
        for (i = 0; i < n; i++) {
            double s = a[i] * w[k];
            out[i] += s;
        }
    }
}

#define FAIL(call, st) do { L->fail_unit = (int64_t)(u - L->units); L->fail_call = (call); \
        L->fail_status = (st); return FMI_FAILED; } while (0)

/* master._read: getReal (all outputs on a recorded step, else the interface values),
 * Y of the unit, divergence check (|x| <= bound, finite) */
static int read_unit(loop_t *L, unit_t *u)
{
    int64_t n, i;
    int st;
    if (!u->n_out)
        return DONE;
    n = L->recording ? u->n_out : u->n_if_out;
    if (!n)
        return DONE;
    st = u->get_real(u->component, u->out_vr, (size_t)n, u->out_val);
    if (st > 1)
        FAIL(CALL_GET_REAL, st);
    for (i = 0; i < u->n_if_out; i++)
        L->Y[u->if_start + i] = u->out_val[i];
    for (i = 0; i < n; i++) {
        if (!(fabs(u->out_val[i]) <= L->bound)) {
            L->fail_unit = (int64_t)(u - L->units);
            return DIVERGED;
        }
    }
    return DONE;
}

static int set_and_step(loop_t *L, unit_t *u, double t)
{
    int64_t i;
    int st;
    if (u->n_in) {
        const double *src = u->end_mode ? L->W_end : L->W_mean;
        for (i = 0; i < u->n_in; i++)
            u->in_val[i] = src[u->in_src[i]];
        st = u->set_real(u->component, u->in_vr, (size_t)u->n_in, u->in_val);
        if (st > 1)
            FAIL(CALL_SET_REAL, st);
    }
    st = u->do_step(u->component, t, L->h, 1);
    if (st > 1)
        FAIL(CALL_DO_STEP, st);
    return DONE;
}

/* results._record of an explicit step (iterations 1, residual 0) */
static int record(loop_t *L, double t)
{
    double *row = L->rec + L->row * L->n_cols;
    int64_t j, i;
    int st;
    for (j = 0; j < L->n_units; j++) {
        unit_t *u = L->units + j;
        for (i = 0; i < u->c1 - u->c0; i++)
            row[u->c0 + i] = u->out_val[u->rec_real_pos[i]];
        if (u->n_ri) {
            st = u->get_integer(u->component, u->ri_vr, (size_t)u->n_ri, u->ri_val);
            if (st > 1)
                FAIL(CALL_GET_INTEGER, st);
            for (i = 0; i < u->n_ri; i++)
                row[u->c1 + i] = (double)u->ri_val[i];
        }
        if (u->n_rb) {
            st = u->get_boolean(u->component, u->rb_vr, (size_t)u->n_rb, u->rb_val);
            if (st > 1)
                FAIL(CALL_GET_BOOLEAN, st);
            for (i = 0; i < u->n_rb; i++)
                row[u->c2 + i] = (double)u->rb_val[i];
        }
    }
    L->rec_time[L->row] = t;
    L->rec_iter[L->row] = 1;
    L->rec_res[L->row] = 0.0;
    L->row += 1;
    return DONE;
}

/* Steps n_begin .. n_end - 1.  Returns DONE, FMI_FAILED or DIVERGED (fail_* and
 * recording tell where); fail_step is the step in progress (or the last one done). */
int fastloop_run(loop_t *L, int64_t n_begin, int64_t n_end)
{
    const int64_t n_if = L->n_if;
    double *U_n = L->U_hist, *U_nm1 = L->U_hist + n_if, *U_nm2 = L->U_hist + 2 * n_if;
    int64_t n, j, i;
    int r;
    for (n = n_begin; n < n_end; n++) {
        const double t = L->t0 + (double)n * L->h;
        const int64_t done = n + 1;
        const int64_t p = n < L->p_max ? n : L->p_max;
        const int64_t q = L->p_max < 1 ? L->p_max : 1;
        L->fail_step = n;
        L->recording = (done % L->every == 0) || done == L->n_steps;
        if (L->pred_mean)
            combine(L->W_mean, L->mean_weights + 3 * p, p + 1, U_n, n_if, n_if);
        if (L->pred_end)
            combine(L->W_end, L->end_weights + 3 * p, p + 1, U_n, n_if, n_if);
        for (j = 0; j < L->n_units; j++) {
            unit_t *u = L->units + L->sequence[j];
            if ((r = set_and_step(L, u, t)) != DONE)
                return r;
            if (L->gauss_seidel) {
                double *Y_s = L->Y + u->if_start;
                if ((r = read_unit(L, u)) != DONE)
                    return r;
                if (u->end_fresh)
                    for (i = 0; i < u->n_if_out; i++)
                        L->W_end[u->if_start + i] = Y_s[i];
                if (u->mean_fresh) {
                    double *W = L->W_mean + u->if_start;
                    if (q == 0) {
                        for (i = 0; i < u->n_if_out; i++)
                            W[i] = Y_s[i];
                    } else {
                        const double *Un_s = U_n + u->if_start;
                        double *tmp = L->scratch + u->if_start;
                        const double *fw = L->follower_weights;
                        for (i = 0; i < u->n_if_out; i++)
                            W[i] = Y_s[i] * fw[0];
                        for (i = 0; i < u->n_if_out; i++) {
                            tmp[i] = Un_s[i] * fw[1];
                            W[i] += tmp[i];
                        }
                    }
                }
            }
        }
        if (!L->gauss_seidel)
            for (j = 0; j < L->n_units; j++)
                if ((r = read_unit(L, L->units + j)) != DONE)
                    return r;
        for (i = 0; i < n_if; i++) {      /* U_hist[1:] = U_hist[:-1]; U_n = Y */
            U_nm2[i] = U_nm1[i];
            U_nm1[i] = U_n[i];
            U_n[i] = L->Y[i];
        }
        if (L->recording && (r = record(L, L->t0 + (double)done * L->h)) != DONE)
            return r;
    }
    return DONE;
}
