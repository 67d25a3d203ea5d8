/* Yaw-roll tractor-semitrailer model (tank combination), see fmu/README.md.
 *
 * Frames: ISO 8855. Each unit k (0 tractor, 1 trailer) has a road-plane, yaw-aligned frame with
 * origin O_k on the ground: O_0 = tractor front-axle centre, O_1 = kingpin ground point.
 * Generalized speeds w = [u, v, r1, r2, p1, p2]: tractor forward/lateral velocity of O_0 in
 * the tractor frame, yaw rates, sprung roll rates. The fifth-wheel constraint (equal horizontal
 * velocity of the hitch point on both sprung masses) is built into the trailer kinematics, so
 * the equations of motion follow from Kane's method with a 6x6 mass matrix.
 * Each sprung mass rolls about a horizontal roll axis at height hr[k]; a point on it at distance
 * a behind O_k and h above the roll axis sits at (-a, -h sin(phi), hr + h cos(phi)).
 *
 * State x: X, Y, psi1, psi2, u, v, r1, r2, phi1, p1, phi2, p2, Fy[6] (relaxed tyre forces), I
 * (speed-controller integral).
 */
#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#endif
#include <math.h>
#include <string.h>
#include <time.h>

#include "model.h"

#define NAX 6
#define NQ 6
enum { QU = 0, QV, QR1, QR2, QP1, QP2 };
enum { SX = 0, SY, SPSI1, SPSI2, SU, SV, SR1, SR2, SPHI1, SP1, SPHI2, SP2, SFY, SINT = SFY + NAX, NX };

#define AXLE_STRIDE (VR_axle2_x_m - VR_axle1_x_m)
#define OUT_STRIDE (VR_Fz_axle2_N - VR_Fz_axle1_N)
_Static_assert(VR_axle6_x_m - VR_axle1_x_m == 5 * AXLE_STRIDE, "axle parameters must be contiguous");
_Static_assert(VR_Fz_axle6_N - VR_Fz_axle1_N == 5 * OUT_STRIDE, "axle outputs must be contiguous");
#define AXP(name, i) (v->r[VR_axle1_##name + AXLE_STRIDE * (i)])
#define P(name) (v->r[VR_##name])

typedef struct {
    double g;
    double ms[2], as[2], hp[2], hr[2], Ixx[2], Izz[2]; /* sprung bodies (trailer incl. payload) */
    double ax[NAX], mu[NAX], T[NAX], Keff[NAX], Cr[NAX], kcs[NAX], fzref[NAX];
    int unit[NAX];
    double xh, d[2];         /* hitch: behind front axle; height above each roll axis */
    double xt, dt;           /* tank centre: behind kingpin; height above trailer roll axis */
    double xD, xT;           /* drive-group centre (behind front axle), trailer-group centre (behind kingpin) */
    double hu, mu_t, Cs, eps, sigma, umin, steer_ratio;
    double mtot, xcg[2];     /* total mass; unit total c.g. behind O_k (unrolled) */
    double kh, ch, kp, ki, amax;
    int speed_on;
    double h_step;
} Derived;

struct ModelData {
    Derived K;
    double x[NX];
};

size_t model_data_size(void) { return sizeof(struct ModelData); }

/* ------------------------------------------------------------------ kinematics */

typedef struct {
    double V[2][NQ]; /* velocity of O_k (unit-frame x, y) = V w */
    double Vdw[2];   /* (dV/dt) w */
    double uk, vk, r, p, s, c;
    int ir, ip;
} UnitKin;

typedef struct {
    double J[3][NQ]; /* point velocity (unit frame x, y, inertial z) = J w */
    double b[3];     /* acceleration = J wdot + b */
} PointKin;

static void point_kin(const UnitKin *U, double a, double h, PointKin *P) {
    for (int j = 0; j < NQ; j++) {
        P->J[0][j] = U->V[0][j];
        P->J[1][j] = U->V[1][j];
        P->J[2][j] = 0.0;
    }
    P->J[0][U->ir] += h * U->s;
    P->J[1][U->ir] -= a;
    P->J[1][U->ip] -= h * U->c;
    P->J[2][U->ip] -= h * U->s;
    const double r = U->r, p = U->p;
    P->b[0] = U->Vdw[0] - r * U->vk + r * r * a + 2.0 * r * h * U->c * p;
    P->b[1] = U->Vdw[1] + r * U->uk + r * r * h * U->s + h * U->s * p * p;
    P->b[2] = -h * U->c * p * p;
}

static double dotq(const double *a, const double *b) {
    double s = 0.0;
    for (int j = 0; j < NQ; j++) s += a[j] * b[j];
    return s;
}

static void add_mass(double M[NQ][NQ], double f[NQ], const PointKin *P, double m) {
    for (int i = 0; i < NQ; i++) {
        for (int j = 0; j < NQ; j++)
            M[i][j] += m * (P->J[0][i] * P->J[0][j] + P->J[1][i] * P->J[1][j] + P->J[2][i] * P->J[2][j]);
        f[i] -= m * (P->J[0][i] * P->b[0] + P->J[1][i] * P->b[1] + P->J[2][i] * P->b[2]);
    }
}

static void add_force(double f[NQ], const PointKin *P, double Fx, double Fy, double Fz) {
    for (int i = 0; i < NQ; i++) f[i] += P->J[0][i] * Fx + P->J[1][i] * Fy + P->J[2][i] * Fz;
}

/* Solve the SPD system M x = f in place (Cholesky). Returns 0 on success. */
static int solve_spd(double M[NQ][NQ], double f[NQ]) {
    for (int j = 0; j < NQ; j++) {
        double d = M[j][j];
        for (int k = 0; k < j; k++) d -= M[j][k] * M[j][k];
        if (!(d > 0.0)) return 1;
        d = sqrt(d);
        M[j][j] = d;
        for (int i = j + 1; i < NQ; i++) {
            double s = M[i][j];
            for (int k = 0; k < j; k++) s -= M[i][k] * M[j][k];
            M[i][j] = s / d;
        }
    }
    for (int i = 0; i < NQ; i++) {
        double s = f[i];
        for (int k = 0; k < i; k++) s -= M[i][k] * f[k];
        f[i] = s / M[i][i];
    }
    for (int i = NQ - 1; i >= 0; i--) {
        double s = f[i];
        for (int k = i + 1; k < NQ; k++) s -= M[k][i] * f[k];
        f[i] = s / M[i][i];
    }
    return 0;
}

/* ------------------------------------------------------------------ tyre */

/* Simplified Magic Formula, lateral force of one axle side [N] for slip alpha [rad] and load Fz [N].
 * C_alpha = kcs Fz (1 - eps (Fz/Fzref - 1)), held at its maximum beyond Fz* = Fzref (1+eps)/(2 eps). */
static double tyre_force(const Derived *K, int i, double alpha, double Fz) {
    if (Fz <= 0.0) return 0.0;
    double fz = Fz;
    if (K->eps > 0.0) {
        double fzmax = K->fzref[i] * (1.0 + K->eps) / (2.0 * K->eps);
        if (fz > fzmax) fz = fzmax;
    }
    double calpha = K->kcs[i] * fz * (1.0 - K->eps * (fz / K->fzref[i] - 1.0)); /* N/rad */
    double D = K->mu_t * Fz;
    double B = calpha / (K->Cs * D);
    return D * sin(K->Cs * atan(B * alpha));
}

/* ------------------------------------------------------------------ derivatives */

typedef struct {
    double w[NQ], wdot[NQ];
    UnitKin U[2];
    double Fz0[NAX], dFz[NAX], alpha[NAX];
    int lifted[NAX];
    double N, Fdrive, delta;
} Aux;

static int derivs(const Derived *K, const Vars *v, const double *x, double *dx, Aux *A) {
    const double u = x[SU], vv = x[SV], r1 = x[SR1], r2 = x[SR2];
    const double phi1 = x[SPHI1], p1 = x[SP1], phi2 = x[SPHI2], p2 = x[SP2];
    const double s1 = sin(phi1), c1 = cos(phi1), s2 = sin(phi2), c2 = cos(phi2);
    const double G = x[SPSI1] - x[SPSI2], sG = sin(G), cG = cos(G), Gd = r1 - r2;
    const double w[NQ] = {u, vv, r1, r2, p1, p2};
    const double g = K->g;
    const double liqFx = P(liquid_Fx_N), liqFy = P(liquid_Fy_N), liqFz = P(liquid_Fz_N), liqMx = P(liquid_Mx_Nm);

    UnitKin U[2];
    memset(U, 0, sizeof U);
    U[0].V[0][QU] = 1.0;
    U[0].V[1][QV] = 1.0;
    U[0].uk = u;
    U[0].vk = vv;
    U[0].r = r1;
    U[0].p = p1;
    U[0].s = s1;
    U[0].c = c1;
    U[0].ir = QR1;
    U[0].ip = QP1;

    /* hitch point on the tractor sprung mass: horizontal velocity A1 w, (dA1/dt) w */
    const double d1 = K->d[0], d2 = K->d[1], xh = K->xh;
    double A1[2][NQ] = {{0}};
    A1[0][QU] = 1.0;
    A1[0][QR1] = d1 * s1;
    A1[1][QV] = 1.0;
    A1[1][QR1] = -xh;
    A1[1][QP1] = -d1 * c1;
    const double A1w[2] = {u + d1 * s1 * r1, vv - xh * r1 - d1 * c1 * p1};
    const double A1dw[2] = {d1 * c1 * p1 * r1, d1 * s1 * p1 * p1};
    for (int j = 0; j < NQ; j++) {
        U[1].V[0][j] = cG * A1[0][j] - sG * A1[1][j];
        U[1].V[1][j] = sG * A1[0][j] + cG * A1[1][j];
    }
    U[1].V[0][QR2] -= d2 * s2;
    U[1].V[1][QP2] += d2 * c2;
    U[1].uk = cG * A1w[0] - sG * A1w[1] - d2 * s2 * r2;
    U[1].vk = sG * A1w[0] + cG * A1w[1] + d2 * c2 * p2;
    U[1].Vdw[0] = Gd * (-sG * A1w[0] - cG * A1w[1]) + cG * A1dw[0] - sG * A1dw[1] - d2 * c2 * p2 * r2;
    U[1].Vdw[1] = Gd * (cG * A1w[0] - sG * A1w[1]) + sG * A1dw[0] + cG * A1dw[1] - d2 * s2 * p2 * p2;
    U[1].r = r2;
    U[1].p = p2;
    U[1].s = s2;
    U[1].c = c2;
    U[1].ir = QR2;
    U[1].ip = QP2;

    /* vertical loads: lever rule over the equalized axle groups (steer | drive 2-3 | trailer 4-6) */
    const double Lz = -(liqFy * s2 + liqFz * c2); /* downward load of the liquid on the trailer */
    const double W1 = K->ms[0] * g, W2 = K->ms[1] * g;
    const double RT = (W2 * K->as[1] + Lz * K->xt) / K->xT;
    const double N = W2 + Lz - RT;
    const double Rf = (W1 * (K->xD - K->as[0]) + N * (K->xD - xh)) / K->xD;
    const double RD = W1 + N - Rf;
    double Fz0[NAX];
    Fz0[0] = Rf + K->mu[0] * g;
    Fz0[1] = 0.5 * RD + K->mu[1] * g;
    Fz0[2] = 0.5 * RD + K->mu[2] * g;
    for (int i = 3; i < NAX; i++) Fz0[i] = RT / 3.0 + K->mu[i] * g;

    const double delta = P(steering_wheel_angle_rad) / K->steer_ratio;
    const double sd = sin(delta), cd = cos(delta);

    /* speed controller */
    double Fdrive = 0.0, dI = 0.0;
    if (K->speed_on) {
        const double err = P(target_speed_mps) - u;
        const double cmd = K->kp * err + K->ki * x[SINT];
        double acc = cmd;
        if (acc > K->amax) acc = K->amax;
        if (acc < -K->amax) acc = -K->amax;
        Fdrive = K->mtot * acc;
        dI = (acc == cmd || err * cmd < 0.0) ? err : 0.0;
    }

    double M[NQ][NQ];
    double f[NQ];
    memset(M, 0, sizeof M);
    memset(f, 0, sizeof f);

    double dFz[NAX], alpha[NAX];
    int lifted[NAX];
    for (int i = 0; i < NAX; i++) {
        const int k = K->unit[i];
        const UnitKin *Uk = &U[k];
        PointKin Pa;
        point_kin(Uk, K->ax[i], 0.0, &Pa);
        add_mass(M, f, &Pa, K->mu[i]);

        const double ux = Uk->uk > K->umin ? Uk->uk : K->umin;
        const double vy = dotq(Pa.J[1], w);
        const double di = (i == 0) ? delta : 0.0;
        alpha[i] = di - atan2(vy, ux);

        /* load transfer (Fz_R - Fz_L)/2 from the axle's roll balance about its roll centre;
         * the unsprung inertia term uses the steady lateral acceleration u_k r_k */
        const double Fy = x[SFY + i];
        const double Flat = (i == 0) ? Fy * cd : Fy;
        const double hr = K->hr[k];
        const double unspr = K->mu[i] * Uk->uk * Uk->r * (K->hu - hr);
        const double Msusp = K->Keff[i] * (k == 0 ? phi1 : phi2) + K->Cr[i] * (k == 0 ? p1 : p2);
        const double demand = (Msusp + hr * Flat + unspr) / K->T[i];
        const double cap = Fz0[i] > 0.0 ? 0.5 * Fz0[i] : 0.0;
        double d = demand;
        lifted[i] = 0;
        if (d >= cap) {
            d = cap;
            lifted[i] = 1;
        } else if (d <= -cap) {
            d = -cap;
            lifted[i] = 1;
        }
        dFz[i] = d;
        /* after lift-off the axle can only pass the moment its remaining wheel supports */
        const double Mact = lifted[i] ? d * K->T[i] - hr * Flat - unspr : Msusp;
        f[Uk->ip] -= Mact;

        const double FzL = 0.5 * Fz0[i] - d, FzR = 0.5 * Fz0[i] + d;
        const double Fss = tyre_force(K, i, alpha[i], FzL) + tyre_force(K, i, alpha[i], FzR);
        dx[SFY + i] = (Fss - Fy) * ux / K->sigma;

        double Fx = 0.0, Fyu = Fy;
        if (i == 0) {
            Fx = -Fy * sd;
            Fyu = Fy * cd;
        } else if (i == 1 || i == 2) {
            Fx = 0.5 * Fdrive;
        }
        add_force(f, &Pa, Fx, Fyu, 0.0);
    }

    /* sprung bodies and gravity */
    for (int k = 0; k < 2; k++) {
        PointKin Ps;
        point_kin(&U[k], K->as[k], K->hp[k], &Ps);
        add_mass(M, f, &Ps, K->ms[k]);
        add_force(f, &Ps, 0.0, 0.0, -K->ms[k] * g);
        M[U[k].ir][U[k].ir] += K->Izz[k];
        M[U[k].ip][U[k].ip] += K->Ixx[k];
    }

    /* fifth wheel: roll spring-damper and the vertical kingpin load on both rolled bodies */
    const double Mh = K->kh * (phi1 - phi2) + K->ch * (p1 - p2);
    f[QP1] -= Mh;
    f[QP2] += Mh;
    PointKin Ph1, Pk2, Ptank;
    point_kin(&U[0], xh, d1, &Ph1);
    point_kin(&U[1], 0.0, d2, &Pk2);
    add_force(f, &Ph1, 0.0, 0.0, -N);
    add_force(f, &Pk2, 0.0, 0.0, N);

    /* liquid loads: trailer-body axes -> road-plane frame */
    point_kin(&U[1], K->xt, K->dt, &Ptank);
    add_force(f, &Ptank, liqFx, liqFy * c2 - liqFz * s2, liqFy * s2 + liqFz * c2);
    f[QP2] += liqMx;

    if (solve_spd(M, f) != 0) return 1;

    const double psi1 = x[SPSI1];
    dx[SX] = u * cos(psi1) - vv * sin(psi1);
    dx[SY] = u * sin(psi1) + vv * cos(psi1);
    dx[SPSI1] = r1;
    dx[SPSI2] = r2;
    dx[SU] = f[QU];
    dx[SV] = f[QV];
    dx[SR1] = f[QR1];
    dx[SR2] = f[QR2];
    dx[SPHI1] = p1;
    dx[SP1] = f[QP1];
    dx[SPHI2] = p2;
    dx[SP2] = f[QP2];
    dx[SINT] = dI;

    if (A) {
        memcpy(A->w, w, sizeof w);
        memcpy(A->wdot, f, sizeof f);
        memcpy(A->U, U, sizeof U);
        memcpy(A->Fz0, Fz0, sizeof Fz0);
        memcpy(A->dFz, dFz, sizeof dFz);
        memcpy(A->alpha, alpha, sizeof alpha);
        memcpy(A->lifted, lifted, sizeof lifted);
        A->N = N;
        A->Fdrive = Fdrive;
        A->delta = delta;
    }
    return 0;
}

/* ------------------------------------------------------------------ parameters */

static int fail_param(const ModelEnv *env, const char *msg) {
    model_log(env, MODEL_LOG_ERROR, "parameter error: %s", msg);
    return 1;
}

static int derive(Derived *K, const Vars *v, const ModelEnv *env) {
    memset(K, 0, sizeof *K);
    K->g = P(gravity_mps2);
    K->h_step = P(internal_step_s);
    K->steer_ratio = P(steering_ratio);
    K->hu = P(unsprung_cg_height_m);
    K->mu_t = P(tyre_mu);
    K->Cs = P(tyre_shape_factor);
    K->eps = P(tyre_load_sensitivity);
    K->sigma = P(tyre_relaxation_length_m);
    K->umin = P(tyre_min_speed_mps);
    K->kh = P(hitch_roll_stiffness_Nmprad);
    K->ch = P(hitch_roll_damping_Nmsprad);
    K->kp = P(speed_ctrl_kp_ps);
    K->ki = P(speed_ctrl_ki_ps2);
    K->amax = P(speed_ctrl_max_accel_mps2);
    K->speed_on = v->b[VR_speed_control_enabled] != 0;
    K->hr[0] = P(tractor_roll_centre_height_m);
    K->hr[1] = P(trailer_roll_centre_height_m);
    K->xh = P(fifth_wheel_x_m);
    K->d[0] = P(fifth_wheel_height_m) - K->hr[0];
    K->d[1] = P(fifth_wheel_height_m) - K->hr[1];

    for (int i = 0; i < NAX; i++) {
        K->unit[i] = i < 3 ? 0 : 1;
        K->ax[i] = AXP(x_m, i);
        K->mu[i] = AXP(unsprung_mass_kg, i);
        K->T[i] = AXP(track_m, i);
        const double ks = AXP(roll_stiffness_Nmprad, i);
        const double kt = AXP(tyre_vertical_stiffness_Npm, i) * K->T[i] * K->T[i] / 2.0;
        K->Keff[i] = ks * kt / (ks + kt);
        K->Cr[i] = AXP(roll_damping_Nmsprad, i);
        K->kcs[i] = AXP(cornering_coeff_prad, i);
        K->fzref[i] = AXP(tyre_reference_load_N, i);
    }
    if (!(K->ax[0] < K->ax[1] && K->ax[1] < K->ax[2]))
        return fail_param(env, "tractor axle positions must increase: axle1_x_m < axle2_x_m < axle3_x_m");
    if (!(K->ax[3] < K->ax[4] && K->ax[4] < K->ax[5]))
        return fail_param(env, "trailer axle positions must increase: axle4_x_m < axle5_x_m < axle6_x_m");
    if (K->ax[3] <= 0.0) return fail_param(env, "trailer axles must be behind the kingpin (axle4_x_m > 0)");
    K->xD = 0.5 * (K->ax[1] + K->ax[2]) - K->ax[0];
    /* the lever rule below measures tractor positions from the front axle */
    if (K->ax[0] != 0.0) return fail_param(env, "axle1_x_m must be 0 (tractor positions are measured from the front axle)");
    K->xT = (K->ax[3] + K->ax[4] + K->ax[5]) / 3.0;
    if (!(K->xh > 0.0 && K->xh < K->ax[2]))
        return fail_param(env, "fifth_wheel_x_m must lie between the steer axle and the last drive axle");

    /* tractor sprung body; its own yaw inertia follows from the whole-tractor value */
    K->ms[0] = P(tractor_sprung_mass_kg);
    K->as[0] = P(tractor_sprung_cg_x_m);
    K->hp[0] = P(tractor_sprung_cg_height_m) - K->hr[0];
    K->Ixx[0] = P(tractor_sprung_roll_inertia_kgm2);
    double m1 = K->ms[0], mx1 = K->ms[0] * K->as[0];
    for (int i = 0; i < 3; i++) {
        m1 += K->mu[i];
        mx1 += K->mu[i] * K->ax[i];
    }
    K->xcg[0] = mx1 / m1;
    double Iz_rest = K->ms[0] * (K->as[0] - K->xcg[0]) * (K->as[0] - K->xcg[0]);
    for (int i = 0; i < 3; i++) Iz_rest += K->mu[i] * (K->ax[i] - K->xcg[0]) * (K->ax[i] - K->xcg[0]);
    K->Izz[0] = P(tractor_yaw_inertia_kgm2) - Iz_rest;
    if (K->Izz[0] <= 0.0) {
        model_log(env, MODEL_LOG_ERROR,
                  "parameter error: tractor_yaw_inertia_kgm2 = %g is smaller than the point-mass inertia %g of the "
                  "sprung c.g. and the axles about the tractor c.g.",
                  P(tractor_yaw_inertia_kgm2), Iz_rest);
        return 1;
    }

    /* trailer sprung body = tare + rigid payload (located longitudinally at the tank centre) */
    const double mt = P(trailer_sprung_mass_kg), xtc = P(trailer_sprung_cg_x_m), ht = P(trailer_sprung_cg_height_m);
    const double mp = P(payload_mass_kg), xp = P(tank_x_behind_kingpin_m);
    const double hp_abs = P(tank_centre_height_m) + P(payload_cg_z_rel_tank_m);
    if (hp_abs < 0.0) return fail_param(env, "payload c.g. below the ground (tank_centre_height_m + payload_cg_z_rel_tank_m < 0)");
    K->ms[1] = mt + mp;
    K->as[1] = (mt * xtc + mp * xp) / K->ms[1];
    const double h2 = (mt * ht + mp * hp_abs) / K->ms[1];
    K->hp[1] = h2 - K->hr[1];
    K->Ixx[1] = P(trailer_sprung_roll_inertia_kgm2) + mt * (ht - h2) * (ht - h2) + P(payload_roll_inertia_kgm2) +
                mp * (hp_abs - h2) * (hp_abs - h2);
    K->Izz[1] = P(trailer_sprung_yaw_inertia_kgm2) + mt * (xtc - K->as[1]) * (xtc - K->as[1]) +
                P(payload_yaw_inertia_kgm2) + mp * (xp - K->as[1]) * (xp - K->as[1]);
    K->xt = xp;
    K->dt = P(tank_centre_height_m) - K->hr[1];
    double m2 = K->ms[1], mx2 = K->ms[1] * K->as[1];
    for (int i = 3; i < NAX; i++) {
        m2 += K->mu[i];
        mx2 += K->mu[i] * K->ax[i];
    }
    K->xcg[1] = mx2 / m2;
    K->mtot = m1 + m2;
    if (K->Ixx[0] + K->ms[0] * K->hp[0] * K->hp[0] <= 0.0 || K->Ixx[1] + K->ms[1] * K->hp[1] * K->hp[1] <= 0.0)
        return fail_param(env, "a sprung mass has zero roll inertia about its roll axis (give it a roll inertia or a c.g. above the roll axis)");

    /* static loads must be positive with zero liquid input */
    const double W1 = K->ms[0] * K->g, W2 = K->ms[1] * K->g;
    const double RT = W2 * K->as[1] / K->xT, N = W2 - RT;
    const double Rf = (W1 * (K->xD - K->as[0]) + N * (K->xD - K->xh)) / K->xD;
    if (RT <= 0.0 || N < 0.0 || Rf <= 0.0 || W1 + N - Rf <= 0.0) {
        model_log(env, MODEL_LOG_ERROR,
                  "parameter error: static loads not positive (front %g N, drive %g N, kingpin %g N, trailer %g N); "
                  "check c.g. positions",
                  Rf, W1 + N - Rf, N, RT);
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------------ outputs */

static int update_outputs(ModelData *m, Vars *v, const ModelEnv *env) {
    const Derived *K = &m->K;
    const double *x = m->x;
    double dx[NX];
    Aux A;
    if (derivs(K, v, x, dx, &A) != 0) {
        model_log(env, MODEL_LOG_ERROR, "mass matrix not positive definite");
        return 1;
    }
    const double psi1 = x[SPSI1], psi2 = x[SPSI2];
    const double c1 = cos(psi1), s1 = sin(psi1), c2 = cos(psi2), s2 = sin(psi2);
    const double sphi1 = sin(x[SPHI1]), sphi2 = sin(x[SPHI2]);

    P(front_axle_x_m) = x[SX];
    P(front_axle_y_m) = x[SY];
    P(tractor_x_m) = x[SX] - K->xcg[0] * c1;
    P(tractor_y_m) = x[SY] - K->xcg[0] * s1;
    P(tractor_yaw_rad) = psi1;
    /* hitch on the (rolled) tractor, then back to the trailer's ground reference point */
    const double hx = x[SX] - K->xh * c1 + K->d[0] * sphi1 * s1;
    const double hy = x[SY] - K->xh * s1 - K->d[0] * sphi1 * c1;
    const double kx = hx - K->d[1] * sphi2 * s2, ky = hy + K->d[1] * sphi2 * c2;
    P(kingpin_x_m) = kx;
    P(kingpin_y_m) = ky;
    P(trailer_x_m) = kx - K->xcg[1] * c2;
    P(trailer_y_m) = ky - K->xcg[1] * s2;
    P(trailer_yaw_rad) = psi2;
    P(trailer_axle_group_x_m) = kx - K->xT * c2;
    P(trailer_axle_group_y_m) = ky - K->xT * s2;
    P(articulation_rad) = psi1 - psi2;
    P(articulation_rate_radps) = x[SR1] - x[SR2];
    P(tractor_speed_mps) = x[SU];
    P(tractor_lateral_velocity_mps) = x[SV];
    P(trailer_speed_mps) = A.U[1].uk;
    P(trailer_lateral_velocity_mps) = A.U[1].vk;
    P(tractor_yaw_rate_radps) = x[SR1];
    P(trailer_yaw_rate_radps) = x[SR2];
    P(road_wheel_angle_rad) = A.delta;
    P(drive_force_N) = A.Fdrive;

    PointKin Pc;
    point_kin(&A.U[0], K->xcg[0], 0.0, &Pc);
    P(tractor_ax_mps2) = dotq(Pc.J[0], A.wdot) + Pc.b[0];
    P(tractor_ay_mps2) = dotq(Pc.J[1], A.wdot) + Pc.b[1];
    point_kin(&A.U[1], K->xcg[1], 0.0, &Pc);
    P(trailer_ay_mps2) = dotq(Pc.J[1], A.wdot) + Pc.b[1];

    P(tractor_roll_rad) = x[SPHI1];
    P(tractor_roll_rate_radps) = x[SP1];
    P(tractor_roll_acc_radps2) = A.wdot[QP1];
    P(trailer_roll_rad) = x[SPHI2];
    P(trailer_roll_rate_radps) = x[SP2];
    P(trailer_roll_acc_radps2) = A.wdot[QP2];

    PointKin Pt;
    point_kin(&A.U[1], K->xt, K->dt, &Pt);
    const double ax = dotq(Pt.J[0], A.wdot) + Pt.b[0];
    const double ay = dotq(Pt.J[1], A.wdot) + Pt.b[1];
    const double az = dotq(Pt.J[2], A.wdot) + Pt.b[2];
    const double cphi2 = cos(x[SPHI2]);
    P(tank_ax_mps2) = ax;
    P(tank_ay_mps2) = ay;
    P(tank_az_mps2) = az;
    P(tank_specific_force_x_mps2) = ax;
    P(tank_specific_force_y_mps2) = ay * cphi2 + (az + K->g) * sphi2;
    P(tank_specific_force_z_mps2) = -ay * sphi2 + (az + K->g) * cphi2;

    /* loads the rigid payload exerts on the tank: -m (a - g) at its c.g., in body axes, moved to
     * the tank centre; the coordinator subtracts them from the liquid's loads (added-mass split) */
    {
        const double mp = P(payload_mass_kg), zr = P(payload_cg_z_rel_tank_m);
        PointKin Pp;
        point_kin(&A.U[1], K->xt, K->dt + zr, &Pp);
        const double apx = dotq(Pp.J[0], A.wdot) + Pp.b[0];
        const double apy = dotq(Pp.J[1], A.wdot) + Pp.b[1];
        const double apz = dotq(Pp.J[2], A.wdot) + Pp.b[2];
        const double fy = apy * cphi2 + (apz + K->g) * sphi2;
        const double fz = -apy * sphi2 + (apz + K->g) * cphi2;
        P(payload_Fx_N) = -mp * apx;
        P(payload_Fy_N) = -mp * fy;
        P(payload_Fz_N) = -mp * fz;
        P(payload_Mx_Nm) = -zr * P(payload_Fy_N) - P(payload_roll_inertia_kgm2) * A.wdot[QP2];
    }

    double sum_d[2] = {0.0, 0.0}, sum_f[2] = {0.0, 0.0};
    int lifts = 0;
    for (int i = 0; i < NAX; i++) {
        double *o = &v->r[VR_Fz_axle1_N + OUT_STRIDE * i];
        const double fl = 0.5 * A.Fz0[i] - A.dFz[i], fr = 0.5 * A.Fz0[i] + A.dFz[i];
        o[VR_Fz_axle1_N - VR_Fz_axle1_N] = A.Fz0[i];
        o[VR_Fz_axle1_left_N - VR_Fz_axle1_N] = fl;
        o[VR_Fz_axle1_right_N - VR_Fz_axle1_N] = fr;
        o[VR_LTR_axle1 - VR_Fz_axle1_N] = A.Fz0[i] > 0.0 ? (fr - fl) / A.Fz0[i] : 0.0;
        o[VR_Fy_axle1_N - VR_Fz_axle1_N] = x[SFY + i];
        o[VR_slip_angle_axle1_rad - VR_Fz_axle1_N] = A.alpha[i];
        sum_d[K->unit[i]] += fr - fl;
        sum_f[K->unit[i]] += A.Fz0[i];
        lifts += A.lifted[i];
    }
    P(LTR_tractor) = sum_d[0] / sum_f[0];
    P(LTR_trailer) = sum_d[1] / sum_f[1];
    P(kingpin_load_N) = A.N;
    v->i[VR_wheel_lift_count] = lifts;
    v->b[VR_wheel_lift] = lifts > 0;
    return 0;
}

/* ------------------------------------------------------------------ model.h interface */

int model_initialize(ModelData *m, Vars *v, const ModelEnv *env) {
    if (derive(&m->K, v, env) != 0) return 1;
    memset(m->x, 0, sizeof m->x);
    m->x[SX] = P(initial_x_m);
    m->x[SY] = P(initial_y_m);
    m->x[SPSI1] = m->x[SPSI2] = P(initial_yaw_rad);
    m->x[SU] = P(initial_speed_mps);
    P(rk4_cpu_time_s) = 0.0;
    v->i[VR_rk4_steps] = 0;
    return update_outputs(m, v, env);
}

static int rk4(const Derived *K, const Vars *v, double *x, double h) {
    double k1[NX], k2[NX], k3[NX], k4[NX], xt[NX];
    if (derivs(K, v, x, k1, NULL)) return 1;
    for (int i = 0; i < NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    if (derivs(K, v, xt, k2, NULL)) return 1;
    for (int i = 0; i < NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    if (derivs(K, v, xt, k3, NULL)) return 1;
    for (int i = 0; i < NX; i++) xt[i] = x[i] + h * k3[i];
    if (derivs(K, v, xt, k4, NULL)) return 1;
    for (int i = 0; i < NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

static double thread_cpu_s(void) {
#if defined(CLOCK_THREAD_CPUTIME_ID)
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

int model_do_step(ModelData *m, Vars *v, double t, double h, const ModelEnv *env) {
    const Derived *K = &m->K;
    const double t0 = thread_cpu_s();
    double rem = h, tt = t;
    int n = 0;
    while (rem > 0.0) {
        double hs = K->h_step;
        if (rem - hs <= 1e-9 * hs) hs = rem; /* last (possibly shorter) sub-step ends exactly at t + h */
        double xsave[NX];
        memcpy(xsave, m->x, sizeof xsave);
        int bad = rk4(K, v, m->x, hs);
        for (int i = 0; i < NX && !bad; i++) bad = !isfinite(m->x[i]);
        if (bad) {
            memcpy(m->x, xsave, sizeof xsave);
            model_log(env, MODEL_LOG_ERROR, "non-finite state (or singular mass matrix) in the RK4 step at t = %.9g s", tt);
            return 1;
        }
        rem -= hs;
        tt += hs;
        n++;
    }
    P(rk4_cpu_time_s) += thread_cpu_s() - t0;
    v->i[VR_rk4_steps] += n;
    return 0;
}

int model_update_outputs(ModelData *m, Vars *v, const ModelEnv *env) { return update_outputs(m, v, env); }
