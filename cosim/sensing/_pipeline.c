/* The image pipeline's per-point work in C: the sub-pixel edge points under the board, the
 * surface height of each column, the board's two-pass line fit and the quality measures
 * (cosim/sensing/pipeline.py and floatboard.py hold the algorithm, its NumPy twin and the
 * documentation; this file is its compiled path, tested against it).
 *
 * Pixel arrays are row-major. Point coordinates follow the NumPy path's types: Y, Z float32
 * pixel units in tank orientation (Y = cx - col, Z = cy - row), lengths in the fit double.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* Steps 2-3 on the masked Canny map e (h x w) and the vertical Sobel gradient gy of the
 * blurred window whose top-left pixel is (r0, c0) in the frame: every edge pixel off the
 * window's first and last rows, refined to sub-pixel height by a parabola through |gy| at
 * the rows above, at and below it, kept if |Y| <= half (the board's columns). Writes at most
 * cap points (row-major order, like cv2.findNonZero); returns how many there are. */
long edge_points(long h, long w, const uint8_t *e, const int16_t *gy, long r0, long c0, double cx, double cy,
                 double half, long cap, float *Y, float *Z, int32_t *col) {
    long n = 0;
    const float fcx = (float)cx, fhalf = (float)half;
    for (long r = 1; r < h - 1; r++)
        for (long c = 0; c < w; c++) {
            if (!e[r * w + c]) continue;
            const float y = fcx - (float)(c + c0);
            if (!(fabsf(y) <= fhalf)) continue;
            const float g0 = fabsf((float)gy[(r - 1) * w + c]), g1 = fabsf((float)gy[r * w + c]);
            const float g2 = fabsf((float)gy[(r + 1) * w + c]);
            const float den = g0 - 2.0f * g1 + g2;
            float off = 0.0f;
            if (den < -1e-6f) {
                off = 0.5f * (g0 - g2) / den;
                off = off < -0.5f ? -0.5f : (off > 0.5f ? 0.5f : off);
            }
            if (n < cap) {
                Y[n] = y;
                Z[n] = (float)(cy - ((double)(r + r0) + (double)off));
                col[n] = (int32_t)(c + c0);
            }
            n++;
        }
    return n;
}

static void tls(long n, const double *y, const double *z, const unsigned char *use, double *theta, double *z0) {
    double sy = 0.0, sz = 0.0;
    long m = 0;
    for (long i = 0; i < n; i++)
        if (use[i]) {
            sy += y[i];
            sz += z[i];
            m++;
        }
    if (m < 2) {
        *theta = *z0 = NAN;
        return;
    }
    const double ym = sy / (double)m, zm = sz / (double)m;
    double syz = 0.0, syy = 0.0, szz = 0.0;
    for (long i = 0; i < n; i++)
        if (use[i]) {
            const double dy = y[i] - ym, dz = z[i] - zm;
            syz += dy * dz;
            syy += dy * dy;
            szz += dz * dz;
        }
    *theta = 0.5 * atan2(2.0 * syz, syy - szz);
    *z0 = zm - tan(*theta) * ym;
}

/* The float board as a line fit (floatboard.fit_board_line): orthogonal least squares over
 * |y| <= L/2, then over the points within L/2 of the rod point along that line.
 * out = (theta [rad], z at the rod [m], points used); NaN angle if fewer than 2 points.
 * work: n bytes of scratch. */
void board_fit(long n, const double *y, const double *z, double board_length_m, unsigned char *work, double *out) {
    const double half = 0.5 * board_length_m;
    long used = 0;
    for (long i = 0; i < n; i++) {
        work[i] = isfinite(y[i]) && isfinite(z[i]) && fabs(y[i]) <= half;
        used += work[i];
    }
    double theta, z0;
    tls(n, y, z, work, &theta, &z0);
    if (!isfinite(theta)) {
        out[0] = out[1] = NAN;
        out[2] = (double)used;
        return;
    }
    const double c = cos(theta), s = sin(theta);
    used = 0;
    for (long i = 0; i < n; i++) {
        work[i] = isfinite(y[i]) && isfinite(z[i]) && fabs(y[i] * c + (z[i] - z0) * s) <= half;
        used += work[i];
    }
    tls(n, y, z, work, &theta, &z0);
    out[0] = theta;
    out[1] = z0;
    out[2] = (double)used;
}

/* Steps 4-5 and the quality measures for the n edge points (Y, Z, col) under the board and
 * the robust guide line (angle tg [rad], Z at Y = 0 zg [px]). Per column the surface is the
 * point nearest the guide and the points within inlier_px of it; their mean height is the
 * column's. Writes out = (theta, z0 [m], points in the fit, points under the fitted board,
 * outlier fraction, coverage, largest jump [px], largest gap / columns) and returns 0, or 1
 * when the board fit has fewer than two columns (out[2] still set). work_*: n-sized scratch. */
int board_read(long n, const float *Y, const float *Z, const int32_t *col, double tg, double zg, double inlier_px,
               double px_per_m, double board_length_m, double cx, float *r, long *order, double *ys, double *zs,
               int32_t *surf_col, float *surf_r, unsigned char *extra, unsigned char *work, double *out) {
    const float c = (float)cos(tg), sn = (float)sin(tg), fzg = (float)zg, finl = (float)inlier_px;
    long cmin = 0, cmax = -1;
    for (long i = 0; i < n; i++) {
        r[i] = c * (Z[i] - fzg) - sn * Y[i];
        if (i == 0 || col[i] < cmin) cmin = col[i];
        if (i == 0 || col[i] > cmax) cmax = col[i];
    }
    /* stable order by (column, |r|): counting sort on the column, insertion sort on |r| */
    const long nc = n ? cmax - cmin + 1 : 0;
    long *start = calloc((size_t)nc + 1, sizeof(long));
    if (nc && !start) return 2;
    for (long i = 0; i < n; i++) start[col[i] - cmin + 1]++;
    for (long k = 0; k < nc; k++) start[k + 1] += start[k];
    long *fill = malloc(((size_t)nc + 1) * sizeof(long));
    if (nc && !fill) {
        free(start);
        return 2;
    }
    for (long k = 0; k <= nc; k++) fill[k] = start[k];
    for (long i = 0; i < n; i++) order[fill[col[i] - cmin]++] = i;
    long m = 0; /* columns with points */
    for (long k = 0; k < nc; k++) {
        const long a = start[k], b = start[k + 1];
        if (a == b) continue;
        for (long i = a + 1; i < b; i++) {
            const long v = order[i];
            long j = i - 1;
            while (j >= a && fabsf(r[order[j]]) > fabsf(r[v])) {
                order[j + 1] = order[j];
                j--;
            }
            order[j + 1] = v;
        }
        const long f = order[a];
        double sw = 0.0, swz = 0.0;
        for (long i = a; i < b; i++) {
            const long p = order[i];
            extra[p] = fabsf(r[p] - r[f]) > finl;
            if (!extra[p]) {
                sw += 1.0;
                swz += (double)Z[p];
            }
        }
        surf_col[m] = col[f];
        surf_r[m] = r[f];
        ys[m] = (double)(Y[f] / (float)px_per_m);
        zs[m] = swz / sw / px_per_m;
        m++;
    }
    free(start);
    free(fill);
    double fit[3];
    board_fit(m, ys, zs, board_length_m, work, fit);
    out[0] = fit[0];
    out[1] = fit[1];
    out[2] = fit[2];
    if (!isfinite(fit[0])) return 1;
    const double theta = fit[0], z0 = fit[1];
    const float fc = (float)cos(theta), fs = (float)sin(theta), zrod = (float)(z0 * px_per_m);
    const double half = 0.5 * board_length_m * px_per_m;
    const float fhalf = (float)half;
    long on = 0, outl = 0;
    for (long i = 0; i < n; i++) {
        const int board = fabsf(Y[i] * fc + (Z[i] - zrod) * fs) <= fhalf;
        on += board;
        outl += board && extra[i];
    }
    const double reach = half * cos(theta);
    const long c_lo = (long)ceil(cx - reach), c_hi = (long)floor(cx + reach);
    const long n_cols = c_hi - c_lo + 1 > 1 ? c_hi - c_lo + 1 : 1;
    long inside = 0, prev = c_lo - 1;
    double max_gap = 0.0, max_jump = 0.0;
    for (long k = 0; k < m; k++) {
        if (k > 0 && surf_col[k] - surf_col[k - 1] == 1) {
            const double jmp = fabsf(surf_r[k] - surf_r[k - 1]);
            if (jmp > max_jump) max_jump = jmp;
        }
        if (surf_col[k] >= c_lo && surf_col[k] <= c_hi) {
            inside++;
            if ((double)(surf_col[k] - prev - 1) > max_gap) max_gap = (double)(surf_col[k] - prev - 1);
            prev = surf_col[k];
        }
    }
    if ((double)(c_hi + 1 - prev - 1) > max_gap) max_gap = (double)(c_hi + 1 - prev - 1);
    out[3] = (double)on;
    out[4] = (double)outl / (double)(on > 1 ? on : 1);
    out[5] = (double)inside / (double)n_cols;
    out[6] = max_jump;
    out[7] = max_gap / (double)n_cols;
    return 0;
}
