/* hydroelastic native FMU runtime: a generic FMI 2.0 co-simulation slave that steps
 * discrete linear operators computed by the Python side (fmus/native/lower.py).
 *
 * It knows no physics.  <resources>/native.bin holds (docs/native-fmus.md, "File format"):
 * registers x (all mutable state, with their initial values), constants k (matrices,
 * weights, spectra, wave components), the variable table (value reference -> register or
 * baked value) and two programs of operations on x and k: INIT (run when initialisation
 * ends) and STEP (run by every doStep).  The FMU state is the register array (plus the
 * clock), so get/set/serialise state are copies of it.
 *
 * Operations: GEMV (dense, column-major), COPY, ADD, SUB, ADDK, NEG, TIME, SETTIME, WAVE
 * (r(t) sum_k [cos th_k, sin th_k] coef_k), RING (push into a doubled ring), CONV (direct
 * FIR on the ring window), CONVB (the FIR in blocks: far parts by FFT correlation, near
 * parts by a product), BAND (tridiagonal product), CHECKF (finite), CHECKL (max |x| <=
 * limit), SPEED (the held velocity integrated, and extrapolated to the step's end).  Compiled with fmpy's FMI 2 headers; C99, libm only.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define MAGIC "HENATIV1"
#define OPW 16          /* int64 words per operation */
#define TIME_TOLERANCE 1e-9

enum { OP_GEMV = 1, OP_COPY, OP_ADD, OP_SUB, OP_ADDK, OP_NEG, OP_TIME, OP_SETTIME, OP_WAVE,
       OP_RING, OP_CONV, OP_CONVB, OP_BAND, OP_CHECKF, OP_CHECKL, OP_SPEED };
/* variable kinds */
enum { V_INPUT = 0, V_OUTPUT = 1, V_FIXED = 2, V_TUNABLE = 3, V_CALC = 4 };
enum { T_REAL = 0, T_INT = 1, T_BOOL = 2 };
enum { M_INSTANTIATED, M_INIT, M_STEP, M_TERMINATED };

typedef struct { int64_t vr, type, kind, slot, name; double baked, lo, hi; } Var;

/* FFT tables of one length N (power of two): per-stage twiddles, contiguous (stage len at
 * offset len/2 - 1, exp(-2 pi i j / len)) */
typedef struct { int64_t N; double *twr, *twi; int32_t *rev; } FFTPlan;

typedef struct {
    /* shared, read-only after loading */
    int64_t nx, nk, nvars, ninit, nstep, nstr, nwork;
    double h;                      /* the communication step size the operators are for */
    double *x0, *k;
    Var *vars;
    int64_t *init_ops, *step_ops;
    char *str;
    /* per instance */
    double *x, *work;
    FFTPlan plan;
    double time, start;
    int mode, failed, refused;
    char msg[512];
    fmi2String name;
    const fmi2CallbackFunctions *cb;
    int logging;
} Model;

typedef struct { double *x; double time; int failed; } State;

static const char *state_names[] = {"instantiated state", "initialisation mode", "step mode",
                                    "terminated state"};

static void logmsg(Model *m, fmi2Status status, const char *category, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 4, 5)))
#endif
    ;
#include <stdarg.h>
static void logmsg(Model *m, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[600];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* the message itself as the format, its '%' doubled: a host that formats the variadic
     * message and one that prints it as it comes both show the text */
    char esc[1200];
    size_t j = 0;
    for (size_t i = 0; buf[i] && j + 2 < sizeof esc; i++) {
        if (buf[i] == '%') esc[j++] = '%';
        esc[j++] = buf[i];
    }
    esc[j] = 0;
    if (m && m->cb && m->cb->logger)
        m->cb->logger(m->cb->componentEnvironment, m->name, status, category, esc);
}

/* ---------------------------------------------------------------- loading */
static char *resource_path(const char *uri, const char *file) {
    const char *p = uri ? uri : "";
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
#ifdef _WIN32
    if (p[0] == '/' && p[1] && p[2] == ':') p++;
#endif
    size_t n = strlen(p);
    char *out = (char *)malloc(n + strlen(file) + 2);
    if (!out) return NULL;
    size_t j = 0;
    for (size_t i = 0; i < n; i++) {          /* percent-decoding */
        if (p[i] == '%' && i + 2 < n) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else {
            out[j++] = p[i];
        }
    }
    if (j > 0 && out[j - 1] != '/') out[j++] = '/';
    strcpy(out + j, file);
    return out;
}

static int read_exact(FILE *f, void *dst, size_t bytes) {
    return bytes == 0 || fread(dst, 1, bytes, f) == bytes;
}

static int load(Model *m, const char *uri, char *why, size_t nwhy) {
    char *path = resource_path(uri, "native.bin");
    if (!path) { snprintf(why, nwhy, "out of memory"); return 0; }
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(why, nwhy, "cannot open %s (fmuResourceLocation %s)", path, uri ? uri : "NULL");
        free(path);
        return 0;
    }
    char magic[8];
    int64_t hdr[8];
    int ok = read_exact(f, magic, 8) && memcmp(magic, MAGIC, 8) == 0 && read_exact(f, hdr, sizeof hdr)
             && read_exact(f, &m->h, sizeof(double));
    if (!ok) {
        snprintf(why, nwhy, "%s is not a native operator file of this runtime (%s)", path, MAGIC);
        fclose(f); free(path); return 0;
    }
    m->nx = hdr[0]; m->nk = hdr[1]; m->nvars = hdr[2]; m->ninit = hdr[3]; m->nstep = hdr[4];
    m->nstr = hdr[5]; m->nwork = hdr[6];
    m->x0 = (double *)malloc(sizeof(double) * (size_t)(m->nx ? m->nx : 1));
    m->x = (double *)malloc(sizeof(double) * (size_t)(m->nx ? m->nx : 1));
    m->k = (double *)malloc(sizeof(double) * (size_t)(m->nk ? m->nk : 1));
    m->vars = (Var *)malloc(sizeof(Var) * (size_t)(m->nvars ? m->nvars : 1));
    m->init_ops = (int64_t *)malloc(sizeof(int64_t) * OPW * (size_t)(m->ninit + 1));
    m->step_ops = (int64_t *)malloc(sizeof(int64_t) * OPW * (size_t)(m->nstep + 1));
    m->str = (char *)malloc((size_t)m->nstr + 1);
    m->work = (double *)malloc(sizeof(double) * (size_t)(m->nwork ? m->nwork : 1));
    ok = m->x0 && m->x && m->k && m->vars && m->init_ops && m->step_ops && m->str && m->work
         && read_exact(f, m->x0, sizeof(double) * (size_t)m->nx)
         && read_exact(f, m->k, sizeof(double) * (size_t)m->nk)
         && read_exact(f, m->vars, sizeof(Var) * (size_t)m->nvars)
         && read_exact(f, m->init_ops, sizeof(int64_t) * OPW * (size_t)m->ninit)
         && read_exact(f, m->step_ops, sizeof(int64_t) * OPW * (size_t)m->nstep)
         && read_exact(f, m->str, (size_t)m->nstr);
    fclose(f);
    if (!ok) {
        snprintf(why, nwhy, "%s is truncated or memory ran out", path);
        free(path); return 0;
    }
    free(path);
    m->str[m->nstr] = 0;
    memcpy(m->x, m->x0, sizeof(double) * (size_t)m->nx);
    return 1;
}

static void release(Model *m) {
    if (!m) return;
    free(m->x0); free(m->x); free(m->k); free(m->vars); free(m->init_ops); free(m->step_ops);
    free(m->str); free(m->work); free((void *)m->name);
    free(m->plan.twr); free(m->plan.twi); free(m->plan.rev);
    free(m);
}

/* ---------------------------------------------------------------- numerics */
/* the hot loops in an AVX2 and a baseline version, picked at load time where the toolchain
 * can (GCC/clang on x86-64 ELF); no FMA (-ffp-contract=off): the same rounding either way */
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__)
#define HOT __attribute__((target_clones("avx2", "default")))
#else
#define HOT
#endif
/* y (m) = [y +] A x, A column-major (m, n).  With GCC/clang: rows in passes of 16 (four
 * vectors of sums in flight, which hide the adds' latency), the last 1-15 rows in one more
 * pass (vectors of 4 and single sums side by side: a lone row summed alone waits on each
 * add).  Each y_i is summed over j in order from 0 whatever its pass: the same bits. */
#ifdef __GNUC__
typedef double v4d __attribute__((vector_size(32)));
/* rows i0 .. i0 + 4 NV + NS - 1 in one pass over the columns (NV, NS constants) */
#define GEMV_PASS(NV, NS) do {                                                              \
        v4d s_[(NV) > 0 ? (NV) : 1];                                                    \
        double t_[(NS) > 0 ? (NS) : 1];                                                 \
        for (int q = 0; q < (NV); q++) s_[q] = (v4d){0, 0, 0, 0};                       \
        for (int q = 0; q < (NS); q++) t_[q] = 0.0;                                     \
        const double *a = A + i0;                                                       \
        for (int64_t j = 0; j < n; j++, a += m) {                                       \
            const double xs = x[j];                                                     \
            const v4d xj = {xs, xs, xs, xs};                                            \
            for (int q = 0; q < (NV); q++) {                                            \
                v4d aq;                                                                 \
                memcpy(&aq, a + 4 * q, sizeof aq);                                      \
                s_[q] += aq * xj;                                                       \
            }                                                                           \
            for (int q = 0; q < (NS); q++) t_[q] += a[4 * (NV) + q] * xs;               \
        }                                                                               \
        double o_[4 * ((NV) > 0 ? (NV) : 1)];                                           \
        for (int q = 0; q < (NV); q++) memcpy(o_ + 4 * q, &s_[q], sizeof s_[q]);        \
        for (int r = 0; r < 4 * (NV); r++) y[i0 + r] = acc ? y[i0 + r] + o_[r] : o_[r]; \
        for (int q = 0; q < (NS); q++)                                                  \
            y[i0 + 4 * (NV) + q] = acc ? y[i0 + 4 * (NV) + q] + t_[q] : t_[q];          \
    } while (0)
#endif
HOT static void gemv(int64_t m, int64_t n, const double *restrict A, const double *restrict x,
                     double *restrict y, int acc) {
    int64_t i0 = 0;
#ifdef __GNUC__
    for (; i0 + 16 <= m; i0 += 16) GEMV_PASS(4, 0);
    switch (m - i0) {
    case 1: GEMV_PASS(0, 1); break;   case 2: GEMV_PASS(0, 2); break;
    case 3: GEMV_PASS(0, 3); break;   case 4: GEMV_PASS(1, 0); break;
    case 5: GEMV_PASS(1, 1); break;   case 6: GEMV_PASS(1, 2); break;
    case 7: GEMV_PASS(1, 3); break;   case 8: GEMV_PASS(2, 0); break;
    case 9: GEMV_PASS(2, 1); break;   case 10: GEMV_PASS(2, 2); break;
    case 11: GEMV_PASS(2, 3); break;  case 12: GEMV_PASS(3, 0); break;
    case 13: GEMV_PASS(3, 1); break;  case 14: GEMV_PASS(3, 2); break;
    case 15: GEMV_PASS(3, 3); break;  default: break;
    }
#else
    /* rows in blocks of 8 (then 4, then 1) whose sums stay in registers over the columns */
    for (; i0 + 8 <= m; i0 += 8) {
        double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        const double *a = A + i0;
        for (int64_t j = 0; j < n; j++, a += m) {
            const double xj = x[j];
            for (int r = 0; r < 8; r++) s[r] += a[r] * xj;
        }
        for (int r = 0; r < 8; r++) y[i0 + r] = acc ? y[i0 + r] + s[r] : s[r];
    }
    for (; i0 + 4 <= m; i0 += 4) {
        double s[4] = {0, 0, 0, 0};
        const double *a = A + i0;
        for (int64_t j = 0; j < n; j++, a += m) {
            const double xj = x[j];
            for (int r = 0; r < 4; r++) s[r] += a[r] * xj;
        }
        for (int r = 0; r < 4; r++) y[i0 + r] = acc ? y[i0 + r] + s[r] : s[r];
    }
    if (i0 < m) {                               /* the last 1-3 rows, column by column */
        const int64_t r = m - i0;
        double s[4] = {0, 0, 0, 0};
        const double *a = A + i0;
        for (int64_t j = 0; j < n; j++, a += m) {
            const double xj = x[j];
            for (int64_t q = 0; q < r; q++) s[q] += a[q] * xj;
        }
        for (int64_t q = 0; q < r; q++) y[i0 + q] = acc ? y[i0 + q] + s[q] : s[q];
    }
#endif
}

/* y (m) = A x, A row-major (m, n): each y_j a dot product over the contiguous row, in
 * 16 partial sums (another order of the additions than one by one: round-off ~1e-16) */
HOT static void dot_rows(int64_t m, int64_t n, const double *restrict A,
                         const double *restrict x, double *restrict y) {
    for (int64_t j = 0; j < m; j++) {
        const double *restrict a = A + j * n;
        int64_t i = 0;
        double s = 0.0;
#ifdef __GNUC__
        typedef double v4d __attribute__((vector_size(32)));
        v4d s0 = {0, 0, 0, 0}, s1 = s0, s2 = s0, s3 = s0, a0, a1, a2, a3, x0, x1, x2, x3;
        for (; i + 16 <= n; i += 16) {
            memcpy(&a0, a + i, 32); memcpy(&a1, a + i + 4, 32);
            memcpy(&a2, a + i + 8, 32); memcpy(&a3, a + i + 12, 32);
            memcpy(&x0, x + i, 32); memcpy(&x1, x + i + 4, 32);
            memcpy(&x2, x + i + 8, 32); memcpy(&x3, x + i + 12, 32);
            s0 += a0 * x0; s1 += a1 * x1; s2 += a2 * x2; s3 += a3 * x3;
        }
        const v4d t = (s0 + s1) + (s2 + s3);
        double q[4];
        memcpy(q, &t, 32);
        s = (q[0] + q[1]) + (q[2] + q[3]);
#endif
        for (; i < n; i++) s += a[i] * x[i];
        y[j] = s;
    }
}

/* FFT tables of one length N (power of two): see plan_fft */

static int plan_fft(FFTPlan *p, int64_t N) {
    if (p->N == N) return 1;
    free(p->twr); free(p->twi); free(p->rev);
    p->twr = (double *)malloc(sizeof(double) * (size_t)N);
    p->twi = (double *)malloc(sizeof(double) * (size_t)N);
    p->rev = NULL;
    if (!p->twr || !p->twi) { p->N = 0; return 0; }
    for (int64_t len = 2; len <= N; len <<= 1)
        for (int64_t j = 0; j < len / 2; j++) {
            const double a = -2.0 * 3.14159265358979323846 * (double)j / (double)len;
            p->twr[len / 2 - 1 + j] = cos(a);
            p->twi[len / 2 - 1 + j] = sin(a);
        }
    p->N = N;
    return 1;
}

/* radix-2 Stockham complex FFT (split re / im; natural order in and out, no bit
 * reversal: every pass reads and writes memory in sequence), sign -1 forward, +1 inverse
 * (unscaled); wr, wi: work arrays of N */
HOT static void fft(const FFTPlan *p, double *re, double *im, double *wr, double *wi, int sign) {
    const int64_t N = p->N;
    double *xr = re, *xi = im, *yr = wr, *yi = wi;
    const double sg = (double)(-sign);          /* the table holds the forward sign */
    for (int64_t n = N, s = 1; n > 1; n >>= 1, s <<= 1) {
        const int64_t m = n / 2;
        const double *tr = p->twr + m - 1, *ti = p->twi + m - 1;
        if (s >= 4) {
#ifdef __GNUC__
            typedef double v4d __attribute__((vector_size(32)));
            for (int64_t q0 = 0; q0 < m; q0++) {
                const double w_r = tr[q0], w_i = sg * ti[q0];
                const v4d vwr = {w_r, w_r, w_r, w_r}, vwi = {w_i, w_i, w_i, w_i};
                const double *ar = xr + s * q0, *ai = xi + s * q0;
                const double *br = xr + s * (q0 + m), *bi = xi + s * (q0 + m);
                double *cr = yr + s * 2 * q0, *ci = yi + s * 2 * q0;
                double *dr = cr + s, *di = ci + s;
                for (int64_t q = 0; q < s; q += 4) {
                    v4d a_r, a_i, b_r, b_i;
                    memcpy(&a_r, ar + q, 32); memcpy(&a_i, ai + q, 32);
                    memcpy(&b_r, br + q, 32); memcpy(&b_i, bi + q, 32);
                    const v4d c_r = a_r + b_r, c_i = a_i + b_i;
                    const v4d e_r = a_r - b_r, e_i = a_i - b_i;
                    const v4d d_r = e_r * vwr - e_i * vwi, d_i = e_r * vwi + e_i * vwr;
                    memcpy(cr + q, &c_r, 32); memcpy(ci + q, &c_i, 32);
                    memcpy(dr + q, &d_r, 32); memcpy(di + q, &d_i, 32);
                }
            }
            double *t = xr; xr = yr; yr = t;
            t = xi; xi = yi; yi = t;
            continue;
#endif
        }
        for (int64_t q0 = 0; q0 < m; q0++) {
            const double w_r = tr[q0], w_i = sg * ti[q0];
            for (int64_t q = 0; q < s; q++) {
                const double a_r = xr[q + s * q0], a_i = xi[q + s * q0];
                const double b_r = xr[q + s * (q0 + m)], b_i = xi[q + s * (q0 + m)];
                const double e_r = a_r - b_r, e_i = a_i - b_i;
                yr[q + s * 2 * q0] = a_r + b_r;
                yi[q + s * 2 * q0] = a_i + b_i;
                yr[q + s * (2 * q0 + 1)] = e_r * w_r - e_i * w_i;
                yi[q + s * (2 * q0 + 1)] = e_r * w_i + e_i * w_r;
            }
        }
        double *t = xr; xr = yr; yr = t;
        t = xi; xi = yi; yi = t;
    }
    if (xr != re) {
        memcpy(re, xr, sizeof(double) * (size_t)N);
        memcpy(im, xi, sizeof(double) * (size_t)N);
    }
}

/* far parts (B, n) of a block: row b = sum_s Wr[s] window[s + b] by FFT correlation on N
 * points: Y(f) = G(f) X(f), G = conj(rfft(Wr)) (N/2+1, n, n), split (see below); two
 * real channels per complex transform */
HOT static void far_parts(const FFTPlan *p, int64_t n, int64_t C, int64_t B, const double *G,
                      const double *window, double *far, double *work) {
    const int64_t N = p->N, H = N / 2 + 1;
    double *Xr = work, *Xi = Xr + H * n, *re = Xi + H * n, *im = re + N;
    double *Yr = im + N, *Yi = Yr + H * n, *wr = Yi + H * n, *wi = wr + N;
    for (int64_t j = 0; j < n; j += 2) {
        const int two = j + 1 < n;
        for (int64_t t = 0; t < N; t++) {
            re[t] = t < C ? window[t * n + j] : 0.0;
            im[t] = (two && t < C) ? window[t * n + j + 1] : 0.0;
        }
        fft(p, re, im, wr, wi, -1);
        for (int64_t f = 0; f < H; f++) {      /* X_j = (Z_f + conj Z_-f) / 2, X_j+1 = (Z_f - conj Z_-f) / 2i */
            const int64_t g = f ? N - f : 0;
            Xr[f * n + j] = 0.5 * (re[f] + re[g]);
            Xi[f * n + j] = 0.5 * (im[f] - im[g]);
            if (two) {
                Xr[f * n + j + 1] = 0.5 * (im[f] + im[g]);
                Xi[f * n + j + 1] = -0.5 * (re[f] - re[g]);
            }
        }
    }
    /* Y_i(f) = sum_j G_ij(f) X_j(f); G split (H, n_j, n_i) real parts then imaginary parts:
     * the inner loop runs over i, contiguous, no reduction */
    const double *Gre = G, *Gim = G + H * n * n;
    for (int64_t f = 0; f < H; f++) {
        const double *restrict gr = Gre + f * n * n, *restrict gi = Gim + f * n * n;
        double *restrict yr = Yr + f * n, *restrict yi = Yi + f * n;
        int64_t i0 = 0;
#ifdef __GNUC__
        typedef double v4d __attribute__((vector_size(32)));
        for (; i0 + 8 <= n; i0 += 8) {         /* 8 rows: the sums in registers */
            v4d r0 = {0, 0, 0, 0}, r1 = r0, s0 = r0, s1 = r0, a0, a1, b0, b1;
            for (int64_t j = 0; j < n; j++) {
                const double xr = Xr[f * n + j], xi = Xi[f * n + j];
                const v4d vr = {xr, xr, xr, xr}, vi = {xi, xi, xi, xi};
                memcpy(&a0, gr + j * n + i0, 32); memcpy(&a1, gr + j * n + i0 + 4, 32);
                memcpy(&b0, gi + j * n + i0, 32); memcpy(&b1, gi + j * n + i0 + 4, 32);
                r0 += a0 * vr - b0 * vi; r1 += a1 * vr - b1 * vi;
                s0 += a0 * vi + b0 * vr; s1 += a1 * vi + b1 * vr;
            }
            memcpy(yr + i0, &r0, 32); memcpy(yr + i0 + 4, &r1, 32);
            memcpy(yi + i0, &s0, 32); memcpy(yi + i0 + 4, &s1, 32);
        }
#endif
        if (i0 == n) continue;
        for (int64_t i = i0; i < n; i++) { yr[i] = 0.0; yi[i] = 0.0; }
        for (int64_t j = 0; j < n; j++) {
            const double xr = Xr[f * n + j], xi = Xi[f * n + j];
            const double *restrict a = gr + j * n, *restrict b = gi + j * n;
            for (int64_t i = i0; i < n; i++) {
                yr[i] += a[i] * xr - b[i] * xi;
                yi[i] += a[i] * xi + b[i] * xr;
            }
        }
    }
    for (int64_t f = 0; f < H; f++) {          /* irfft ignores Im of the 0 and N/2 bins */
        if (f == 0 || f == N / 2) for (int64_t i = 0; i < n; i++) Yi[f * n + i] = 0.0;
    }
    for (int64_t i = 0; i < n; i += 2) {
        const int two = i + 1 < n;
        for (int64_t f = 0; f < H; f++) {      /* Z = Y_i + i Y_i+1 on the half spectrum */
            const double ar = Yr[f * n + i], ai = Yi[f * n + i];
            const double br = two ? Yr[f * n + i + 1] : 0.0, bi = two ? Yi[f * n + i + 1] : 0.0;
            re[f] = ar - bi; im[f] = ai + br;
            if (f && f < N - f) {              /* Z_-f = conj(Y_i) + i conj(Y_i+1) */
                re[N - f] = ar + bi; im[N - f] = -ai + br;
            }
        }
        fft(p, re, im, wr, wi, 1);
        for (int64_t b = 0; b < B; b++) {
            far[b * n + i] = re[b] / (double)N;
            if (two) far[b * n + i + 1] = im[b] / (double)N;
        }
    }
}

static double ramp(double t, double T) {
    if (T <= 0) return t >= 0 ? 1.0 : 0.0;
    double s = t / T;
    s = s < 0 ? 0 : (s > 1 ? 1 : s);
    return 0.5 * (1 - cos(3.14159265358979323846 * s));
}

/* ---------------------------------------------------------------- programs */
static int run(Model *m, const int64_t *ops, int64_t nops, double h, double t_now) {
    double *x = m->x;
    const int rotate = h == m->h;     /* the rotations are for the built step exactly */
    const double *k = m->k;
    for (int64_t p = 0; p < nops; p++) {
        const int64_t *o = ops + OPW * p;
        switch (o[0]) {
        case OP_GEMV: gemv(o[1], o[2], k + o[3], x + o[4], x + o[5], (int)o[6]); break;
        case OP_COPY: memmove(x + o[3], x + o[2], sizeof(double) * (size_t)o[1]); break;
        case OP_ADD: for (int64_t i = 0; i < o[1]; i++) x[o[4] + i] = x[o[2] + i] + x[o[3] + i]; break;
        case OP_SUB: for (int64_t i = 0; i < o[1]; i++) x[o[4] + i] = x[o[2] + i] - x[o[3] + i]; break;
        case OP_ADDK: for (int64_t i = 0; i < o[1]; i++) x[o[3] + i] += k[o[2] + i]; break;
        case OP_NEG: for (int64_t i = 0; i < o[1]; i++) x[o[3] + i] = -x[o[2] + i]; break;
        case OP_TIME: x[o[1]] += h; break;
        case OP_SETTIME: x[o[1]] = m->start; break;
        case OP_WAVE: {   /* nc, mm, omega(k), phase(k), coef(k: (mm, 2nc) row-major), t, out,
                           * ramp(k), rot(k: [cos w h; sin w h] or -1), phasors(x: [c; s]),
                           * count(x or -1), K: the phasors by rotation, exact every K steps */
            const int64_t nc = o[1], mm = o[2];
            const double *om = k + o[3], *ph = k + o[4];
            const double t = x[o[6]];
            double *restrict cs = x + o[10], *restrict sn = cs + nc, *tph = sn + nc;
            const int64_t cnt = o[11] >= 0 ? (int64_t)x[o[11]] : 0;
            /* the time advanced since the phasors' time: h + e, e the round-off of the
             * accumulated clock (a few ulp of t), turned by to first order in omega e */
            const double e = (t - *tph) - h;
            if (o[9] < 0 || !rotate || cnt % o[12] == 0 || !(fabs(e) <= 1e-9 * h)) {
                for (int64_t c = 0; c < nc; c++) {
                    const double th = om[c] * t + ph[c];
                    cs[c] = cos(th);
                    sn[c] = sin(th);
                }
            } else {
                const double *rc = k + o[9], *rs = rc + nc;
                for (int64_t c = 0; c < nc; c++) {
                    const double we = om[c] * e;
                    const double r_c = rc[c] - rs[c] * we, r_s = rs[c] + rc[c] * we;
                    const double a = cs[c], b = sn[c];
                    cs[c] = a * r_c - b * r_s;
                    sn[c] = b * r_c + a * r_s;
                }
            }
            *tph = t;
            if (o[11] >= 0) x[o[11]] = (double)(cnt + 1);
            double *out = x + o[7];
            dot_rows(mm, 2 * nc, k + o[5], cs, out);    /* coef (mm, 2nc) row-major */
            const double r = ramp(t, k[o[8]]);
            if (r != 1.0) for (int64_t j = 0; j < mm; j++) out[j] *= r;
            break;
        }
        case OP_RING: {   /* n, C, v, ring, pos, count */
            const int64_t n = o[1], C = o[2];
            int64_t pos = (int64_t)x[o[5]];
            memcpy(x + o[4] + pos * n, x + o[3], sizeof(double) * (size_t)n);
            memcpy(x + o[4] + (pos + C) * n, x + o[3], sizeof(double) * (size_t)n);
            x[o[5]] = (double)(pos + 1 < C ? pos + 1 : 0);
            x[o[6]] += 1.0;
            break;
        }
        case OP_CONV: {   /* n, C, W(k, (n, C n) col-major), ring, pos, out: out = -W window */
            const int64_t n = o[1], C = o[2];
            const double *win = x + o[4] + (int64_t)x[o[5]] * n;
            double *out = x + o[6];
            gemv(n, C * n, k + o[3], win, out, 0);
            for (int64_t i = 0; i < n; i++) out[i] = -out[i];
            break;
        }
        case OP_CONVB: {  /* n, C, B, N, near(k), G(k), ring, pos, count, block start, far, out */
            const int64_t n = o[1], C = o[2], B = o[3], N = o[4];
            const double *win = x + o[7] + (int64_t)x[o[8]] * n;
            double *far = x + o[11], *out = x + o[12];
            const int64_t count = (int64_t)x[o[9]];
            const int64_t b = count - (int64_t)x[o[10]];
            if (x[o[10]] >= 0 && b > 0 && b < B) {
                gemv(n, b * n, k + o[5] + (B - b) * n * n, win + (C - b) * n, out, 0);
                for (int64_t i = 0; i < n; i++) out[i] = -(out[i] + far[b * n + i]);
            } else {
                if (!plan_fft(&m->plan, N)) {
                    snprintf(m->msg, sizeof m->msg, "out of memory (FFT of %d points)", (int)N);
                    return 0;
                }
                far_parts(&m->plan, n, C, B, k + o[6], win, far, m->work);
                x[o[10]] = (double)count;
                for (int64_t i = 0; i < n; i++) out[i] = -far[i];
            }
            break;
        }
        case OP_BAND: {   /* r, d0, up, lo (k), src, dst */
            const int64_t r = o[1];
            const double *d0 = k + o[2], *up = k + o[3], *lo = k + o[4], *s = x + o[5];
            double *y = x + o[6];
            for (int64_t i = 0; i < r; i++) y[i] = d0[i] * s[i];
            for (int64_t i = 0; i + 1 < r; i++) y[i] += up[i] * s[i + 1];
            for (int64_t i = 1; i < r; i++) y[i] += lo[i - 1] * s[i - 1];
            break;
        }
        case OP_SPEED: {  /* n, v, v_mean, h_mean, x, v_end: x += h v; v_end = v + (v -
                           * v_mean) h / 2 / gap, gap = (h_mean (or h) + h) / 2 the distance
                           * of the two step means; then v_mean = v, h_mean = h (the
                           * floating-point operations of fmus.hydro.radiation.HydroModel.advance
                           * in its order) */
            const int64_t n = o[1];
            const double *v = x + o[2];
            double *vm = x + o[3], *hm = x + o[4], *xi = x + o[5], *ve = x + o[6];
            const double gap = 0.5 * ((*hm != 0.0 ? *hm : h) + h);
            const double f = 0.5 * h / gap;
            for (int64_t i = 0; i < n; i++) {
                ve[i] = v[i] + (v[i] - vm[i]) * f;
                vm[i] = v[i];
            }
            *hm = h;
            for (int64_t i = 0; i < n; i++) xi[i] += h * v[i];
            break;
        }
        case OP_CHECKF: { /* n, src, name, is_output */
            double sum = 0.0;
            for (int64_t i = 0; i < o[1]; i++) sum += x[o[2] + i];
            if (isfinite(sum)) break;
            for (int64_t i = 0; i < o[1]; i++) {
                if (!isfinite(x[o[2] + i])) {
                    if (o[4]) snprintf(m->msg, sizeof m->msg, "output %s became non-finite", m->str + o[3]);
                    else snprintf(m->msg, sizeof m->msg, "input %s[%d] = %g is not finite",
                                  m->str + o[3], (int)(i + 1), x[o[2] + i]);
                    return 0;
                }
            }
            break;
        }
        case OP_CHECKL: { /* n, src, limit slot */
            double ss = 0.0, lim = x[o[3]], worst = 0.0;
            for (int64_t i = 0; i < o[1]; i++) ss += x[o[2] + i] * x[o[2] + i];
            if (ss <= lim * lim) break;
            for (int64_t i = 0; i < o[1]; i++) if (fabs(x[o[2] + i]) > worst) worst = fabs(x[o[2] + i]);
            if (!(worst <= lim)) {
                snprintf(m->msg, sizeof m->msg, "deflection |w| = %.6g m exceeds deflection_limit "
                         "= %.17g m at t = %.6g s", worst, lim, t_now + h);
                return 0;
            }
            break;
        }
        default:
            snprintf(m->msg, sizeof m->msg, "unknown operation %d in the operator file", (int)o[0]);
            return 0;
        }
    }
    return 1;
}

/* ---------------------------------------------------------------- FMI */
#define MODEL(c) Model *m = (Model *)(c); if (!m) return fmi2Error
static fmi2Status refuse(Model *m, const char *call, const char *why) {
    logmsg(m, fmi2Error, "logStatusError", "%s instance '%s': %s refused: %s", "native FMU",
           m->name, call, why);
    if (strcmp(call, "fmi2DoStep") != 0) m->refused++;
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    MODEL(c);
    (void)n; (void)cat;
    m->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible,
                              fmi2Boolean logging) {
    (void)guid; (void)visible;
    Model *m = (Model *)calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->cb = cb;
    size_t ln = strlen(name ? name : "");
    char *nm = (char *)malloc(ln + 1);
    if (!nm) { free(m); return NULL; }
    memcpy(nm, name ? name : "", ln + 1);
    m->name = nm;
    m->logging = logging;
    if (type != fmi2CoSimulation) {
        logmsg(m, fmi2Error, "logStatusError", "fmi2Instantiate: this FMU is co-simulation only");
        release(m);
        return NULL;
    }
    char why[400];
    if (!load(m, res, why, sizeof why)) {
        logmsg(m, fmi2Error, "logStatusError", "fmi2Instantiate failed: %s", why);
        release(m);
        return NULL;
    }
    m->mode = M_INSTANTIATED;
    return m;
}

void fmi2FreeInstance(fmi2Component c) { release((Model *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    MODEL(c);
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (m->mode != M_INSTANTIATED)
        return refuse(m, "fmi2SetupExperiment", "allowed after instantiation only");
    if (!isfinite(start)) return refuse(m, "fmi2SetupExperiment", "startTime is not finite");
    m->start = m->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    MODEL(c);
    if (m->mode != M_INSTANTIATED) return refuse(m, "fmi2EnterInitializationMode", state_names[m->mode]);
    m->mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    MODEL(c);
    if (m->mode != M_INIT)
        return refuse(m, "fmi2ExitInitializationMode", "allowed after fmi2EnterInitializationMode only");
    if (!run(m, m->init_ops, m->ninit, m->h, m->time)) {
        logmsg(m, fmi2Fatal, "logStatusFatal", "instance '%s': exitInitializationMode failed: %s",
               m->name, m->msg);
        m->failed = 1;
        return fmi2Fatal;
    }
    m->mode = M_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    MODEL(c);
    if (m->mode == M_TERMINATED) return refuse(m, "fmi2Terminate", "the instance is terminated already");
    m->mode = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    MODEL(c);
    memcpy(m->x, m->x0, sizeof(double) * (size_t)m->nx);
    m->mode = M_INSTANTIATED;
    m->failed = m->refused = 0;
    m->time = m->start = 0.0;
    return fmi2OK;
}

static Var *find(Model *m, fmi2ValueReference vr, int type) {
    /* the table is sorted by value reference (lower.py writes it so) */
    int64_t lo = 0, hi = m->nvars - 1;
    while (lo <= hi) {
        int64_t mid = (lo + hi) / 2;
        if (m->vars[mid].vr == (int64_t)vr) return m->vars[mid].type == type ? &m->vars[mid] : NULL;
        if (m->vars[mid].vr < (int64_t)vr) lo = mid + 1; else hi = mid - 1;
    }
    return NULL;
}

static double value_of(Model *m, const Var *v) {
    return (v->kind == V_FIXED || v->kind == V_CALC) ? v->baked : m->x[v->slot];
}

static fmi2Status get_values(Model *m, const fmi2ValueReference vr[], size_t n, int type,
                             double *dst_r, fmi2Integer *dst_i, fmi2Boolean *dst_b) {
    for (size_t i = 0; i < n; i++) {
        Var *v = find(m, vr[i], type);
        if (!v) {
            char why[120];
            snprintf(why, sizeof why, "unknown value reference %u of this type", (unsigned)vr[i]);
            return refuse(m, "fmi2Get", why);
        }
        double val = value_of(m, v);
        if (dst_r) dst_r[i] = val;
        if (dst_i) dst_i[i] = (fmi2Integer)val;
        if (dst_b) dst_b[i] = val != 0.0;
    }
    return fmi2OK;
}

static fmi2Status set_values(Model *m, const fmi2ValueReference vr[], size_t n, int type,
                             const double *vals) {
    const char *call = type == T_REAL ? "fmi2SetReal" : type == T_INT ? "fmi2SetInteger" : "fmi2SetBoolean";
    char why[400];
    if (m->mode == M_TERMINATED) return refuse(m, call, "the instance is terminated");
    for (size_t i = 0; i < n; i++) {          /* check all first: a refused call changes nothing */
        Var *v = find(m, vr[i], type);
        if (!v) {
            snprintf(why, sizeof why, "unknown value reference %u of this type", (unsigned)vr[i]);
            return refuse(m, call, why);
        }
        const char *nm = m->str + v->name;
        if (v->kind == V_OUTPUT || v->kind == V_CALC) {
            snprintf(why, sizeof why, "%s is an output (or calculated parameter): it cannot be set", nm);
            return refuse(m, call, why);
        }
        if (v->kind == V_FIXED) {
            double b = v->baked, x = vals[i];
            if (!(x == b || fabs(x - b) <= 1e-12 * fabs(b))) {
                snprintf(why, sizeof why, "parameter %s = %.17g: this native FMU was built with %s "
                         "= %.17g, its operators are computed for it (rebuild it with the value: "
                         "hydroelastic build --native --set %s=..., or use the Python FMU)",
                         nm, x, nm, b, nm);
                return refuse(m, call, why);
            }
            if (m->mode == M_STEP && x != b) {
                snprintf(why, sizeof why, "parameter %s is fixed", nm);
                return refuse(m, call, why);
            }
        }
        if (v->kind == V_TUNABLE && !(vals[i] > v->lo && vals[i] <= v->hi)) {
            snprintf(why, sizeof why, "parameter %s = %.17g must be in (%g, %g]", nm, vals[i], v->lo, v->hi);
            return refuse(m, call, why);
        }
    }
    for (size_t i = 0; i < n; i++) {
        Var *v = find(m, vr[i], type);
        if (v->kind == V_INPUT || v->kind == V_TUNABLE) m->x[v->slot] = vals[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    MODEL(c);
    return get_values(m, vr, n, T_REAL, value, NULL, NULL);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    MODEL(c);
    return get_values(m, vr, n, T_INT, NULL, value, NULL);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    MODEL(c);
    return get_values(m, vr, n, T_BOOL, NULL, NULL, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    MODEL(c);
    (void)vr; (void)value;
    return n ? refuse(m, "fmi2GetString", "this FMU has no String variables") : fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    MODEL(c);
    return set_values(m, vr, n, T_REAL, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    MODEL(c);
    double buf[64];
    for (size_t s = 0; s < n; s += 64) {
        size_t q = n - s < 64 ? n - s : 64;
        for (size_t i = 0; i < q; i++) buf[i] = (double)value[s + i];
        fmi2Status st = set_values(m, vr + s, q, T_INT, buf);
        if (st != fmi2OK) return st;
    }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    MODEL(c);
    double buf[64];
    for (size_t s = 0; s < n; s += 64) {
        size_t q = n - s < 64 ? n - s : 64;
        for (size_t i = 0; i < q; i++) buf[i] = value[s + i] ? 1.0 : 0.0;
        fmi2Status st = set_values(m, vr + s, q, T_BOOL, buf);
        if (st != fmi2OK) return st;
    }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    MODEL(c);
    (void)vr; (void)value;
    return n ? refuse(m, "fmi2SetString", "this FMU has no String variables") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    MODEL(c);
    (void)noSetPrior;
    char why[400];
    if (m->mode != M_STEP) {
        snprintf(why, sizeof why, "doStep(t = %.12g s) in %s", t, state_names[m->mode]);
        return refuse(m, "fmi2DoStep", why);
    }
    if (m->refused) {
        m->refused = 0;
        return refuse(m, "fmi2DoStep", "not taken: call(s) were refused since the last step "
                                       "(see the log). The next doStep proceeds");
    }
    if (m->failed) {
        logmsg(m, fmi2Error, "logStatusError", "doStep refused after an earlier error: %s", m->msg);
        return fmi2Discard;
    }
    if (!(fabs(h - m->h) <= 1e-9 * m->h)) {
        snprintf(why, sizeof why, "doStep(t = %.12g s, h = %.17g s): this native FMU's operators "
                 "are computed for the step h = %.17g s (rebuild it for another step)", t, h, m->h);
        return refuse(m, "fmi2DoStep", why);
    }
    if (!(fabs(t - m->time) <= TIME_TOLERANCE * (fabs(t) > 1.0 ? fabs(t) : 1.0))) {
        snprintf(why, sizeof why, "doStep(t = %.12g s): the FMU is at t = %.12g s (the communication "
                 "point must be the end of the previous step)", t, m->time);
        return refuse(m, "fmi2DoStep", why);
    }
    if (!run(m, m->step_ops, m->nstep, h, t)) {
        m->failed = 1;
        logmsg(m, fmi2Error, "logStatusError", "instance '%s': doStep at t = %.6g s failed: %s",
               m->name, t, m->msg);
        return fmi2Discard;
    }
    m->time += h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { MODEL(c); return refuse(m, "fmi2CancelStep", "steps are synchronous"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    MODEL(c); (void)s; *value = fmi2OK; return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    MODEL(c);
    if (s == fmi2LastSuccessfulTime) { *value = m->time; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    MODEL(c); (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    MODEL(c);
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    MODEL(c); (void)s; (void)value; return fmi2Discard;
}

/* --- state: the registers and the clock */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    MODEL(c);
    State *s = *state ? (State *)*state : (State *)calloc(1, sizeof(State));
    if (!s) return fmi2Error;
    if (!s->x) s->x = (double *)malloc(sizeof(double) * (size_t)(m->nx ? m->nx : 1));
    if (!s->x) return fmi2Error;
    memcpy(s->x, m->x, sizeof(double) * (size_t)m->nx);
    s->time = m->time;
    s->failed = m->failed;
    *state = s;
    return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    MODEL(c);
    State *s = (State *)state;
    if (!s) return refuse(m, "fmi2SetFMUstate", "no state given");
    memcpy(m->x, s->x, sizeof(double) * (size_t)m->nx);
    m->time = s->time;
    m->failed = s->failed;
    return fmi2OK;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    MODEL(c);
    if (state && *state) { free(((State *)*state)->x); free(*state); *state = NULL; }
    return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    MODEL(c); (void)state;
    *size = 8 + sizeof(int64_t) + sizeof(double) * (size_t)(m->nx + 2);
    return fmi2OK;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    MODEL(c);
    State *s = (State *)state;
    size_t need = 8 + sizeof(int64_t) + sizeof(double) * (size_t)(m->nx + 2);
    if (!s || size < need) return refuse(m, "fmi2SerializeFMUstate", "buffer too small");
    int64_t nx = m->nx;
    double tf[2] = {s->time, (double)s->failed};
    memcpy(bytes, MAGIC, 8);
    memcpy(bytes + 8, &nx, sizeof nx);
    memcpy(bytes + 16, tf, sizeof tf);
    memcpy(bytes + 32, s->x, sizeof(double) * (size_t)nx);
    return fmi2OK;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    MODEL(c);
    int64_t nx;
    if (size < 32 || memcmp(bytes, MAGIC, 8) != 0) return refuse(m, "fmi2DeSerializeFMUstate", "not a state of this runtime");
    memcpy(&nx, bytes + 8, sizeof nx);
    if (nx != m->nx || size < 32 + sizeof(double) * (size_t)nx)
        return refuse(m, "fmi2DeSerializeFMUstate", "the state belongs to another FMU");
    State *s = (State *)calloc(1, sizeof(State));
    if (!s) return fmi2Error;
    s->x = (double *)malloc(sizeof(double) * (size_t)(nx ? nx : 1));
    if (!s->x) { free(s); return fmi2Error; }
    double tf[2];
    memcpy(tf, bytes + 16, sizeof tf);
    memcpy(s->x, bytes + 32, sizeof(double) * (size_t)nx);
    s->time = tf[0];
    s->failed = (int)tf[1];
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    MODEL(c); (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return refuse(m, "fmi2GetDirectionalDerivative", "not provided");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    MODEL(c); (void)vr; (void)n; (void)order; (void)value;
    return refuse(m, "fmi2SetRealInputDerivatives", "not provided");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    MODEL(c); (void)vr; (void)n; (void)order; (void)value;
    return refuse(m, "fmi2GetRealOutputDerivatives", "not provided");
}
