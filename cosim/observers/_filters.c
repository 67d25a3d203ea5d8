/* The observers' filter arithmetic in C: the unscented Kalman filter steps (cosim/observers/
 * ukf.py holds the algorithm, its NumPy twin and the documentation) and the linear Kalman
 * filter steps of modal-kf (cosim/observers/modal_kf.py, likewise). Loaded by
 * cosim/observers/compiled.py.
 *
 * Layout: row-major doubles. n = state size, np = 2n + 1 sigma points, m = measurement size.
 * W: the sigma-point weights (mean and covariance weights are equal, eq. 41 corrected).
 * All functions return 0 on success, 1 when a matrix is not positive definite (the caller
 * raises with the matrix), 2 on a non-finite result.
 */
#include <math.h>
#include <string.h>

#define UKF_MAX_N 16
#define UKF_MAX_M 8

/* Lower Cholesky factor L (n x n, row-major) of the symmetrised c * A. */
static int chol_lower(long n, double c, const double *A, double *L) {
    for (long i = 0; i < n; i++) {
        for (long j = 0; j <= i; j++) {
            double s = c * 0.5 * (A[i * n + j] + A[j * n + i]);
            for (long k = 0; k < j; k++) s -= L[i * n + k] * L[j * n + k];
            if (i == j) {
                if (!(s > 0.0) || !isfinite(s)) return 1;
                L[i * n + i] = sqrt(s);
            } else {
                L[i * n + j] = s / L[j * n + j];
            }
        }
        for (long j = i + 1; j < n; j++) L[i * n + j] = 0.0;
    }
    return 0;
}

/* P = (P + P^T) / 2 in place; returns 2 if the state x has a non-finite entry, else 0. */
static int symmetrise(long n, double *P, const double *x) {
    for (long i = 0; i < n; i++)
        for (long j = 0; j < i; j++) {
            double s = 0.5 * (P[i * n + j] + P[j * n + i]);
            P[i * n + j] = P[j * n + i] = s;
        }
    for (long i = 0; i < n; i++)
        if (!isfinite(x[i])) return 2;
    return 0;
}

/* Sigma points S (np x n) of (x, P) with spread c = n + kappa (eq. 36):
 * S_0 = x, S_1+k = x + col_k(L), S_1+n+k = x - col_k(L), L L^T = c P. */
int ukf_sigma(long n, double c, const double *x, const double *P, double *S) {
    double L[UKF_MAX_N * UKF_MAX_N];
    if (n > UKF_MAX_N) return 2;
    if (chol_lower(n, c, P, L)) return 1;
    for (long i = 0; i < n; i++) S[i] = x[i];
    for (long k = 0; k < n; k++)
        for (long i = 0; i < n; i++) {
            S[(1 + k) * n + i] = x[i] + L[i * n + k];
            S[(1 + n + k) * n + i] = x[i] - L[i * n + k];
        }
    return 0;
}

/* After the process map: x = W Sf, P = sym(sum W_i d_i d_i^T + Q) (eqs. 39-40), and the
 * sigma points S redrawn from (x, P) for the update. */
int ukf_predict_finish(long n, double c, const double *W, const double *Sf, const double *Q,
                       double *x, double *P, double *S) {
    long np = 2 * n + 1;
    double d[UKF_MAX_N];
    if (n > UKF_MAX_N) return 2;
    for (long i = 0; i < n; i++) {
        double s = 0.0;
        for (long p = 0; p < np; p++) s += W[p] * Sf[p * n + i];
        x[i] = s;
    }
    for (long i = 0; i < n * n; i++) P[i] = 0.0;
    for (long p = 0; p < np; p++) {
        for (long i = 0; i < n; i++) d[i] = Sf[p * n + i] - x[i];
        for (long i = 0; i < n; i++)
            for (long j = 0; j < n; j++) P[i * n + j] += W[p] * d[i] * d[j];
    }
    for (long i = 0; i < n; i++)
        for (long j = 0; j < n; j++) P[i * n + j] += Q[i * n + j];
    if (symmetrise(n, P, x)) return 2;
    return ukf_sigma(n, c, x, P, S);
}

/* Update with the measurement sigmas H (np x m) of the redrawn points S, measurement z and
 * noise R (m x m) (eqs. 42-51): y = z - W H, Sz = sum W dz dz^T + R, Pxz = sum W dx dz^T,
 * K = Pxz Sz^-1, x += K y, P = sym(P - K Sz K^T). Outputs y (m), Sz (m x m), K (n x m). */
int ukf_update(long n, long m, const double *W, const double *S, const double *H, const double *z,
               const double *R, double *x, double *P, double *y, double *Sz, double *K) {
    long np = 2 * n + 1;
    double zp[UKF_MAX_M], dz[UKF_MAX_M], Pxz[UKF_MAX_N * UKF_MAX_M], L[UKF_MAX_M * UKF_MAX_M];
    if (n > UKF_MAX_N || m > UKF_MAX_M) return 2;
    for (long a = 0; a < m; a++) {
        double s = 0.0;
        for (long p = 0; p < np; p++) s += W[p] * H[p * m + a];
        zp[a] = s;
    }
    for (long i = 0; i < m * m; i++) Sz[i] = R[i];
    for (long i = 0; i < n * m; i++) Pxz[i] = 0.0;
    for (long p = 0; p < np; p++) {
        for (long a = 0; a < m; a++) dz[a] = H[p * m + a] - zp[a];
        for (long a = 0; a < m; a++)
            for (long b = 0; b < m; b++) Sz[a * m + b] += W[p] * dz[a] * dz[b];
        for (long i = 0; i < n; i++) {
            double dx = S[p * n + i] - x[i];
            for (long a = 0; a < m; a++) Pxz[i * m + a] += W[p] * dx * dz[a];
        }
    }
    /* K = Pxz Sz^-1 through the Cholesky factor of Sz: each row k of K solves Sz k = pxz */
    if (chol_lower(m, 1.0, Sz, L)) return 1;
    for (long i = 0; i < n; i++) {
        double t[UKF_MAX_M];
        for (long a = 0; a < m; a++) {
            double s = Pxz[i * m + a];
            for (long b = 0; b < a; b++) s -= L[a * m + b] * t[b];
            t[a] = s / L[a * m + a];
        }
        for (long a = m - 1; a >= 0; a--) {
            double s = t[a];
            for (long b = a + 1; b < m; b++) s -= L[b * m + a] * K[i * m + b];
            K[i * m + a] = s / L[a * m + a];
        }
    }
    for (long a = 0; a < m; a++) y[a] = z[a] - zp[a];
    for (long i = 0; i < n; i++) {
        double s = 0.0;
        for (long a = 0; a < m; a++) s += K[i * m + a] * y[a];
        x[i] += s;
    }
    /* P -= K Sz K^T = Pxz K^T */
    for (long i = 0; i < n; i++)
        for (long j = 0; j < n; j++) {
            double s = 0.0;
            for (long a = 0; a < m; a++) s += Pxz[i * m + a] * K[j * m + a];
            P[i * n + j] -= s;
        }
    return symmetrise(n, P, x);
}

/* Linear KF prediction with an input: x = Phi x + G0 w0 + G1 w1, P = Phi P Phi^T + Q
 * (x, P: n; w0, w1: m; Phi n x n, G0, G1 n x m, Q n x n). T: n x n scratch. */
static void kf_predict(long n, long m, const double *Phi, const double *G0, const double *G1, const double *w0,
                const double *w1, const double *Q, double *x, double *P, double *T) {
    double xn[UKF_MAX_N];
    if (n > UKF_MAX_N) return;
    for (long i = 0; i < n; i++) {
        double s = 0.0;
        for (long j = 0; j < n; j++) s += Phi[i * n + j] * x[j];
        for (long j = 0; j < m; j++) s += G0[i * m + j] * w0[j] + G1[i * m + j] * w1[j];
        xn[i] = s;
    }
    memcpy(x, xn, (size_t)n * sizeof(double));
    for (long i = 0; i < n; i++) /* T = Phi P */
        for (long j = 0; j < n; j++) {
            double s = 0.0;
            for (long k = 0; k < n; k++) s += Phi[i * n + k] * P[k * n + j];
            T[i * n + j] = s;
        }
    for (long i = 0; i < n; i++) /* P = T Phi^T + Q */
        for (long j = 0; j < n; j++) {
            double s = 0.0;
            for (long k = 0; k < n; k++) s += T[i * n + k] * Phi[j * n + k];
            P[i * n + j] = s + Q[i * n + j];
        }
}

/* Linear KF correction by one scalar measurement y = h x + pred_offset + v, var(v) = R, in
 * Joseph form: K = P h / S, S = h P h + R, x += K (y - pred), P = P - K (Ph)^T - (Ph) K^T
 * + S K K^T, symmetrised. Returns the innovation y - pred through *innovation. */
static void kf_correct(long n, const double *h, double pred, double R, double y, double *x, double *P,
                double *innovation) {
    double PH[UKF_MAX_N], K[UKF_MAX_N];
    if (n > UKF_MAX_N) return;
    double S = R;
    for (long i = 0; i < n; i++) {
        double s = 0.0;
        for (long j = 0; j < n; j++) s += P[i * n + j] * h[j];
        PH[i] = s;
    }
    for (long i = 0; i < n; i++) S += h[i] * PH[i];
    for (long i = 0; i < n; i++) K[i] = PH[i] / S;
    const double r = y - pred;
    for (long i = 0; i < n; i++) x[i] += K[i] * r;
    for (long i = 0; i < n; i++)
        for (long j = 0; j < n; j++) P[i * n + j] += -K[i] * PH[j] - PH[i] * K[j] + S * K[i] * K[j];
    symmetrise(n, P, x); /* the caller reads the state; a non-finite one shows there */
    *innovation = r;
}

/* --- modal-kf: one whole update in one call (cosim.observers.modal_kf, raw reading) ----------
 * The NumPy/Python twin is ModalKF.update with the compiled steps off; the same operations in
 * the same order (tested to 1e-12). Constants c[] (MODAL_C_* below), per mode: the bob height
 * bob_z[n] [m] and the load matrix J (3 x 2n, row-major) of cosim.physics.modal_model.ModalLiquid.
 * Inputs u = [Y'', Z'', phi, phi', phi''] (tank centre, SI); y: the clean board reading [rad]
 * or NaN; stop: the board's signed stop angle when this sample is a reading at it, else 0;
 * stepped: 0 on the first update (the liquid starts at rest relative to the tank).
 * x (2n), P (2n x 2n) updated in place; eq (n): in, the previous update's equilibrium angles,
 * out, this one's. out = theta_qs, innovation, Fy, Fz, Mx, then the estimate's extras (x, mode 1's
 * rate, P00, innovation, reading used). */
enum { MODAL_C_G, MODAL_C_MASS, MODAL_C_I0, MODAL_C_A, MODAL_C_B, MODAL_C_D, MODAL_C_ALPHA1, MODAL_C_TILTED,
       MODAL_C_KREST, MODAL_C_R, MODAL_C_FACTOR_STEP, MODAL_C_TILT_MAX2, MODAL_C_TILT_STEP, MODAL_C_TILT_N, MODAL_C_N };

static void modal_cg(const double *c, double theta, double *ry, double *rz) {
    const double tc = atan2(sin(theta) / c[MODAL_C_B], cos(theta) / c[MODAL_C_A]);
    *ry = c[MODAL_C_A] * c[MODAL_C_D] * sin(tc);
    *rz = -c[MODAL_C_B] * c[MODAL_C_D] * cos(tc);
}

static double modal_cg_moment(const double *c, double theta, double fy, double fz) {
    double y, z;
    modal_cg(c, theta, &y, &z);
    return c[MODAL_C_MASS] * (z * fy - y * fz);
}

static void modal_kf_step(long nm, const double *c, const double *bob_z, const double *J, const double *Phi,
                   const double *G0, const double *G1, const double *Q, const double *h, const double *u,
                   double y, double stop, int stepped, double *x, double *P, double *eq, double *T,
                   double *out) {
    const long n = 2 * nm;
    if (n > UKF_MAX_N) return;
    const double g = c[MODAL_C_G], ay = u[0], az = u[1], phi = u[2], dphi = u[3], ddphi = u[4];
    const double cp = cos(phi), sp = sin(phi);
    const double fy = ay * cp + (az + g) * sp, fz = -ay * sp + (az + g) * cp; /* specific force */
    double eq_new[UKF_MAX_N], innovation = 0.0;
    for (long j = 0; j < nm; j++) eq_new[j] = atan2(-(fy - ddphi * bob_z[j]), fz);
    const double th_qs = atan2(-fy, fz);
    if (!stepped) {
        for (long j = 0; j < nm; j++) { x[j] = eq_new[j]; x[nm + j] = 0.0; }
    } else {
        kf_predict(n, nm, Phi, G0, G1, eq, eq_new, Q, x, P, T);
        double pred = 0.0;
        for (long j = 0; j < n; j++) pred += h[j] * x[j];
        pred += c[MODAL_C_KREST] * th_qs;
        if (!isnan(y)) {
            kf_correct(n, h, pred, c[MODAL_C_R], y, x, P, &innovation);
        } else if (stop != 0.0 && fabs(pred) < fabs(stop)) { /* the board says: at least at the stop */
            kf_correct(n, h, pred, c[MODAL_C_R], stop, x, P, &innovation);
        }
    }
    memcpy(eq, eq_new, (size_t)nm * sizeof(double));
    /* loads: the exact quasi-static liquid at the c.g. of the tilted level surface ... */
    double ry, rz;
    modal_cg(c, th_qs, &ry, &rz);
    const double m = c[MODAL_C_MASS];
    const double a_y = ay * cp + (az + g) * sp - ddphi * rz - dphi * dphi * ry;
    const double a_z = -ay * sp + (az + g) * cp + ddphi * ry - dphi * dphi * rz;
    const double qfy = -m * a_y, qfz = -m * a_z;
    double L[3] = {qfy, qfz, ry * qfz - rz * qfy - c[MODAL_C_I0] * ddphi};
    /* ... plus each mode's first-order load J (theta - theta_eq, theta') */
    double d[UKF_MAX_N];
    for (long j = 0; j < n; j++) d[j] = j < nm ? x[j] - eq_new[j] : x[j];
    for (long i = 0; i < 3; i++) {
        double s = 0.0;
        for (long j = 0; j < n; j++) s += J[i * n + j] * d[j];
        L[i] += s;
    }
    if (c[MODAL_C_TILTED] != 0.0) /* mode 1's moment along the exact c.g. locus */
        L[2] += c[MODAL_C_ALPHA1] * (modal_cg_moment(c, x[0], fy, fz) - modal_cg_moment(c, eq_new[0], fy, fz))
                - J[2 * n] * d[0];
    out[0] = th_qs;
    out[1] = innovation;
    out[2] = L[0];
    out[3] = L[1];
    out[4] = L[2];
    /* the estimate's extras (ModalKF._extra_keys order): x, mode 1's rate, P00, innovation, used */
    memcpy(out + 5, x, (size_t)n * sizeof(double));
    out[5 + n] = x[nm];
    out[6 + n] = P[0];
    out[7 + n] = innovation;
    out[8 + n] = isnan(y) ? 0.0 : 1.0;
}

/* The key of the step matrices under the specific force (fy, fz) over a step dt [s]: (dt in ns,
 * ModalLiquid.frequency_key) with the same arithmetic as cosim/physics/modal_model.py, so that both
 * paths pick the same matrices; tilt = TiltFactor's fine table (NULL: frequency_law fixed). */
static void modal_key(const double *c, const double *tilt, double dt, double fy, double fz, double *key) {
    key[0] = nearbyint(dt * 1e9);  /* Python's round(): ties to even, as nearbyint's default mode */
    key[1] = key[2] = 0.0;
    if (tilt == NULL) return;
    const double gravity = sqrt(sqrt(fy * fy + fz * fz) / c[MODAL_C_G]), alpha = atan2(fy, fz);
    const long n_fine = (long)c[MODAL_C_TILT_N];
    double xt = alpha * alpha;
    if (xt > c[MODAL_C_TILT_MAX2]) xt = c[MODAL_C_TILT_MAX2];
    xt /= c[MODAL_C_TILT_STEP];
    long i = (long)xt;
    if (i > n_fine - 1) i = n_fine - 1;
    const double factor = sqrt(tilt[i] + (xt - (double)i) * (tilt[i + 1] - tilt[i]));
    key[1] = nearbyint((gravity - 1.0) / c[MODAL_C_FACTOR_STEP]);
    key[2] = nearbyint((factor - 1.0) / c[MODAL_C_FACTOR_STEP]);
}

/* modal_kf_step with its arguments packed: a[] the buffers' addresses (MODAL_A_* order), s[] the
 * scalars (MODAL_S_*). One ctypes call of two arguments instead of eighteen: converting each
 * argument cost more than the update's arithmetic. A step needs the matrices (Phi, G0, G1, Q) of
 * its key (modal_key); s[MODAL_S_KEY] holds the key of those in a[]. Returns 0 (updated), 1 (the
 * matrices of another key are needed: written to s[MODAL_S_KEY], nothing else done; the caller
 * puts them in a[] and calls again) or 2 (dt not finite and positive, nothing done). */
enum { MODAL_A_C, MODAL_A_BOB_Z, MODAL_A_J, MODAL_A_PHI, MODAL_A_G0, MODAL_A_G1, MODAL_A_Q, MODAL_A_H, MODAL_A_U,
       MODAL_A_X, MODAL_A_P, MODAL_A_EQ, MODAL_A_T, MODAL_A_OUT, MODAL_A_TILT, MODAL_A_N };
enum { MODAL_S_NM, MODAL_S_Y, MODAL_S_STOP, MODAL_S_STEPPED, MODAL_S_DT, MODAL_S_KEY, MODAL_S_N = MODAL_S_KEY + 3 };

int modal_kf_packed(double *const *a, double *s) {
    const int stepped = (int)s[MODAL_S_STEPPED];
    if (stepped) {
        const double dt = s[MODAL_S_DT], *u = a[MODAL_A_U], g = a[MODAL_A_C][MODAL_C_G];
        if (!(dt > 0.0) || !isfinite(dt)) return 2;
        const double cp = cos(u[2]), sp = sin(u[2]);
        double key[3];
        modal_key(a[MODAL_A_C], a[MODAL_A_TILT], dt, u[0] * cp + (u[1] + g) * sp, -u[0] * sp + (u[1] + g) * cp, key);
        double *held = s + MODAL_S_KEY;
        if (key[0] != held[0] || key[1] != held[1] || key[2] != held[2]) {
            memcpy(held, key, sizeof key);
            return 1;
        }
    }
    modal_kf_step((long)s[MODAL_S_NM], a[MODAL_A_C], a[MODAL_A_BOB_Z], a[MODAL_A_J], a[MODAL_A_PHI], a[MODAL_A_G0],
                  a[MODAL_A_G1], a[MODAL_A_Q], a[MODAL_A_H], a[MODAL_A_U], s[MODAL_S_Y], s[MODAL_S_STOP],
                  stepped, a[MODAL_A_X], a[MODAL_A_P], a[MODAL_A_EQ], a[MODAL_A_T], a[MODAL_A_OUT]);
    return 0;
}

/* ---- ukf-dmtp-paper: one whole update (cosim/observers/ukf_paper.py holds the algorithm,
 * eqs. 29-51, and its Python twin; convex fusions only) ------------------------------------ */

/* the pendulum kernels' batched step and eval (cosim/pendulum/_kernels.c), passed in by address */
typedef void (*kernel_step_fn)(long n, const double *p, long ps, double *x, const double *u0, const double *u1,
                               long us, double dt, long nsub, double *loads, long ls);
typedef void (*kernel_eval_fn)(long n, const double *p, long ps, const double *x, const double *u, long us,
                               double *qdd, double *loads);

enum { PAPER_C_K, PAPER_C_SPREAD, PAPER_C_Q, PAPER_C_KBOARD, PAPER_C_DT, PAPER_C_NSUB, PAPER_C_N };

/* c: fusion proportion k (eq. 21/22), N + kappa, Q, K of eq. (17), dt, nsub. W: the 5 sigma
 * weights. stepped: 0 at the first sample (no prediction). y: the board reading or NaN.
 * state = (theta, P, innovation), xn = the nominal DMTP state (4), X = the 5 sigma DMTP states
 * (5 x 4), and the filter's buffers (x, P, Q, sigma points, propagated points, redrawn points,
 * innovation, its covariance, the gain) are updated in place. out = (fused rate, Fy, Fz, Mx)
 * of the SP force formula at (theta, rate) with inputs u1. Returns 0, or 10 / 20 / 30 plus the
 * failing step's status (1 not positive definite, 2 non-finite) for eqs. 35 / 40 / 47. */
int paper_ukf_step(const double *c, const double *W, kernel_step_fn dmtp_step, const double *p_dmtp,
                   kernel_eval_fn lsp_eval, const double *p_lsp, const double *u0, const double *u1, int stepped,
                   double y, double *state, double *xn, double *X, double *ux, double *uP, const double *uQ,
                   double *sig, double *sf, double *sigmas_f, double *yv, double *Sz, double *Kg, double *out) {
    const double k = c[PAPER_C_K], w1 = k, w2 = 1.0 - k, den = w1 * w1 + w2 * w2;
    if (stepped) {
        int r;
        ux[0] = state[0];                                           /* (34) */
        ux[1] = 0.0;
        uP[0] = state[1];
        uP[1] = uP[2] = 0.0;
        uP[3] = c[PAPER_C_Q];
        if ((r = ukf_sigma(2, c[PAPER_C_SPREAD], ux, uP, sig))) return 10 + r;  /* (35)-(36) */
        const double base = w1 * xn[0] + w2 * xn[1];
        for (long p = 0; p < 5; p++) {                              /* g1 (29) of theta + w */
            const double lam = ((sig[2 * p] + sig[2 * p + 1]) - base) / den;
            X[4 * p] = xn[0] + lam * w1;
            X[4 * p + 1] = xn[1] + lam * w2;
            X[4 * p + 2] = xn[2];
            X[4 * p + 3] = xn[3];
        }
        dmtp_step(5, p_dmtp, 0, X, u0, u1, 0, c[PAPER_C_DT], (long)c[PAPER_C_NSUB], NULL, 3);  /* (31) */
        for (long p = 0; p < 5; p++) {                              /* g2 (30) */
            sf[2 * p] = k * X[4 * p] + (1.0 - k) * X[4 * p + 1];
            sf[2 * p + 1] = 0.0;
        }
        if ((r = ukf_predict_finish(2, c[PAPER_C_SPREAD], W, sf, uQ, ux, uP, sigmas_f))) return 20 + r;  /* (39)-(40) */
        double xm[4];                                               /* the sigma DMTP states' mean */
        for (long j = 0; j < 4; j++) {
            double s = 0.0;
            for (long p = 0; p < 5; p++) s += W[p] * X[4 * p + j];
            xm[j] = s;
        }
        state[2] = 0.0;
        if (!isnan(y)) {                                            /* (42)-(51), y = theta / K + n */
            double H[5], R = 0.0;
            for (long p = 0; p < 5; p++) H[p] = sigmas_f[2 * p] / c[PAPER_C_KBOARD] + sigmas_f[2 * p + 1];
            if ((r = ukf_update(2, 1, W, sigmas_f, H, &y, &R, ux, uP, yv, Sz, Kg))) return 30 + r;
            state[2] = yv[0];
        }
        state[0] = ux[0];
        state[1] = uP[0];
        const double lam = (state[0] - (w1 * xm[0] + w2 * xm[1])) / den;  /* g1 onto the posterior */
        xn[0] = xm[0] + lam * w1;
        xn[1] = xm[1] + lam * w2;
        xn[2] = xm[2];
        xn[3] = xm[3];
    }
    double xs[2] = {state[0], k * xn[2] + (1.0 - k) * xn[3]}, qdd[1];
    lsp_eval(1, p_lsp, 0, xs, u1, 0, qdd, out + 1);                 /* the SP force formula */
    out[0] = xs[1];
    return 0;
}

/* ---- ukf-dmtp-full: one whole update for the raw board reading through the fusion map
 * (cosim/observers/ukf_full.py holds the algorithm and its Python twin; convex fusions) ---- */

enum { FULL_C_K, FULL_C_SPREAD, FULL_C_KBOARD, FULL_C_DT, FULL_C_NSUB, FULL_C_R, FULL_C_N };

/* c: fusion proportion k, N + kappa, K of eq. (17), dt, nsub, R. X: the 9 sigma DMTP states
 * (the stepper's buffer); the filter's buffers (x, P, Q, sigma points, propagated points,
 * redrawn points, innovation, its covariance, the gain) are updated in place. out =
 * (innovation, fused angle, fused rate, its variance, Fy, Fz, Mx of the SP force formula at
 * them with inputs u1). Returns 0, or 10 / 20 / 30 plus the failing step's status. */
int full_ukf_step(const double *c, const double *W, kernel_step_fn dmtp_step, const double *p_dmtp,
                  kernel_eval_fn lsp_eval, const double *p_lsp, const double *u0, const double *u1, int stepped,
                  double y, double *X, double *ux, double *uP, const double *uQ, double *sig, double *sf,
                  double *sigmas_f, double *yv, double *Sz, double *Kg, double *out) {
    const double k = c[FULL_C_K];
    if (stepped) {
        int r;
        if ((r = ukf_sigma(4, c[FULL_C_SPREAD], ux, uP, sig))) return 10 + r;
        memcpy(X, sig, 9 * 4 * sizeof(double));
        dmtp_step(9, p_dmtp, 0, X, u0, u1, 0, c[FULL_C_DT], (long)c[FULL_C_NSUB], NULL, 3);
        memcpy(sf, X, 9 * 4 * sizeof(double));
        if ((r = ukf_predict_finish(4, c[FULL_C_SPREAD], W, sf, uQ, ux, uP, sigmas_f))) return 20 + r;
        out[0] = 0.0;
        if (!isnan(y)) {
            double H[9], R = c[FULL_C_R];
            for (long p = 0; p < 9; p++)
                H[p] = (k * sigmas_f[4 * p] + (1.0 - k) * sigmas_f[4 * p + 1]) / c[FULL_C_KBOARD];  /* (30), (17) */
            if ((r = ukf_update(4, 1, W, sigmas_f, H, &y, &R, ux, uP, yv, Sz, Kg))) return 30 + r;
            out[0] = yv[0];
        }
    }
    double xs[2] = {k * ux[0] + (1.0 - k) * ux[1], k * ux[2] + (1.0 - k) * ux[3]}, qdd[1];
    out[1] = xs[0];
    out[2] = xs[1];
    out[3] = k * k * uP[0] + 2 * k * (1 - k) * uP[1] + pow(1 - k, 2) * uP[5];
    lsp_eval(1, p_lsp, 0, xs, u1, 0, qdd, out + 4);
    return 0;
}
