/* The image pipeline in C: blur, Canny edges, wall mask, the sub-pixel edge points under the
 * board, the robust guide line, the surface height of each column, the board's two-pass line
 * fit and the quality measures, for one frame window in one call (read_window).
 * cosim/sensing/pipeline.py holds the algorithm, its NumPy / OpenCV twin and the
 * documentation; this file is its compiled path, tested against it (the edge maps against
 * OpenCV's GaussianBlur and Canny pixel for pixel).
 *
 * Pixel arrays are row-major. Point coordinates follow the NumPy path's types: Y, Z float32
 * pixel units in tank orientation (Y = cx - col, Z = cy - row), lengths in the fit double.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* index i of a line of n pixels under OpenCV's BORDER_REFLECT_101 (gfedcb|abcdefgh|gfedcba) */
static inline long reflect101(long i, long n) {
    if (n == 1) return 0;
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
    return i;
}
static inline long replicate(long i, long n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); }

/* cv2.GaussianBlur(src, (k, k), 0) of a uint8 image for k = 1, 3, 5, 7: OpenCV's fixed
 * kernels for these sizes are dyadic ({1 2 1}/4, {1 4 6 4 1}/16, {2 7 14 18 14 7 2}/64), its
 * 8-bit path is bit-exact fixed point, so the result is the integer sum S of the separable
 * weights rounded once: (S + 2^(2b-1)) >> 2b for weights summing to 2^b. Borders reflect-101.
 * src has row stride `stride`; tmp: h x w int32 scratch. Inlined per size, so that the taps
 * are constants the compiler unrolls. */
static inline __attribute__((always_inline)) void blur_sized(long h, long w, const uint8_t *src, long stride,
                                                             const long k, const int32_t *a, const int b,
                                                             int32_t *tmp, uint8_t *dst) {
    const long R = k / 2;
    for (long r = 0; r < h; r++) {
        const uint8_t *s = src + r * stride;
        int32_t *t = tmp + r * w;
        for (long c = R; c < w - R; c++) {
            int32_t acc = 0;
            for (long j = 0; j < k; j++) acc += a[j] * s[c + j - R];
            t[c] = acc;
        }
        for (long c = 0; c < w; c++) {
            if (c == R && w - R > R) c = w - R; /* skip the interior done above */
            int32_t acc = 0;
            for (long j = 0; j < k; j++) acc += a[j] * s[reflect101(c + j - R, w)];
            t[c] = acc;
        }
    }
    const int32_t half = 1 << (2 * b - 1);
    const int32_t *rows[7];
    for (long r = 0; r < h; r++) {
        for (long i = 0; i < k; i++) rows[i] = tmp + reflect101(r + i - R, h) * w;
        uint8_t *d = dst + r * w;
        for (long c = 0; c < w; c++) {
            int32_t acc = 0;
            for (long i = 0; i < k; i++) acc += a[i] * rows[i][c];
            const int32_t v = (acc + half) >> (2 * b);
            d[c] = (uint8_t)(v > 255 ? 255 : v);
        }
    }
}

/* Returns 0, or -1 for a size other than 1, 3, 5, 7. */
static int blur_u8(long h, long w, const uint8_t *src, long stride, long k, int32_t *tmp, uint8_t *dst) {
    static const int32_t k3[] = {1, 2, 1}, k5[] = {1, 4, 6, 4, 1}, k7[] = {2, 7, 14, 18, 14, 7, 2};
    switch (k) {
    case 1:
        for (long r = 0; r < h; r++) memcpy(dst + r * w, src + r * stride, (size_t)w);
        return 0;
    case 3: blur_sized(h, w, src, stride, 3, k3, 2, tmp, dst); return 0;
    case 5: blur_sized(h, w, src, stride, 5, k5, 4, tmp, dst); return 0;
    case 7: blur_sized(h, w, src, stride, 7, k7, 6, tmp, dst); return 0;
    default: return -1;
    }
}

/* 3 x 3 Sobel derivatives of a uint8 image at (r, c) from the rows above (u), at (m) and
 * below (d) and the columns left (cl) and right (cr), borders already applied by the caller:
 * dx = right - left, dy = lower - upper, each smoothed 1 2 1 across (cv2.Sobel, ksize 3). */
static inline void sobel3(const uint8_t *u, const uint8_t *m, const uint8_t *d, long c, long cl, long cr, int *dx,
                          int *dy) {
    *dx = (u[cr] - u[cl]) + 2 * (m[cr] - m[cl]) + (d[cr] - d[cl]);
    *dy = (d[cl] - u[cl]) + 2 * (d[c] - u[c]) + (d[cr] - u[cr]);
}

/* cv2.Canny(g, low, high) with ksize 3 and the L1 gradient: Sobel with replicated borders,
 * magnitude |dx| + |dy|, non-maximum suppression in four sectors (tan 22.5 deg in Q15 as
 * OpenCV rounds it; strict towards the left / upper / diagonal neighbours, >= towards the
 * right / lower), then hysteresis: every candidate above low 8-connected to one above high
 * is an edge. edges: 255 / 0. Scratch: dx, dy (h w int16), mag ((h+2)(w+2) int32), map
 * ((h+2)(w+2) bytes: 0 candidate, 1 not an edge, 2 edge), stack (h w longs). */
static void canny_u8(long h, long w, const uint8_t *g, double low_thresh, double high_thresh, int16_t *dx,
                     int16_t *dy, int32_t *mag, uint8_t *map, long *stack, uint8_t *edges) {
    const int low = (int)floor(low_thresh), high = (int)floor(high_thresh);
    const long ms = w + 2; /* map and magnitude rows carry a border of one pixel */
    memset(mag, 0, sizeof(int32_t) * (size_t)(ms * (h + 2)));
    for (long r = 0; r < h; r++) {
        const uint8_t *u = g + replicate(r - 1, h) * w, *m = g + r * w, *d = g + replicate(r + 1, h) * w;
        int16_t *rx = dx + r * w, *ry = dy + r * w;
        int32_t *rm = mag + (r + 1) * ms + 1;
        for (long c = 1; c < w - 1; c++) { /* the interior without border tests: vectorised */
            int x, y;
            sobel3(u, m, d, c, c - 1, c + 1, &x, &y);
            rx[c] = (int16_t)x, ry[c] = (int16_t)y, rm[c] = abs(x) + abs(y);
        }
        for (long c = 0; c < w; c += (w > 1 ? w - 1 : 1)) { /* first and last columns */
            int x, y;
            sobel3(u, m, d, c, replicate(c - 1, w), replicate(c + 1, w), &x, &y);
            rx[c] = (int16_t)x, ry[c] = (int16_t)y, rm[c] = abs(x) + abs(y);
        }
    }
    memset(map, 1, (size_t)(ms * (h + 2)));
    const int TG22 = (int)(0.4142135623730950488016887242097 * (1 << 15) + 0.5);
    long top = 0;
    for (long r = 0; r < h; r++) {
        int prev_flag = 0;
        for (long c = 0; c < w; c++) {
            const long i = (r + 1) * ms + c + 1;
            const int m = mag[i];
            int keep = 0;
            if (m > low) {
                const int xs = dx[r * w + c], ys = dy[r * w + c];
                const int x = abs(xs), y = abs(ys) << 15, tg22x = x * TG22;
                if (y < tg22x) keep = m > mag[i - 1] && m >= mag[i + 1];
                else if (y > tg22x + (x << 16)) keep = m > mag[i - ms] && m >= mag[i + ms];
                else {
                    const long s = (xs ^ ys) < 0 ? -1 : 1;
                    keep = m > mag[i - ms - s] && m > mag[i + ms + s];
                }
            }
            if (!keep) {
                prev_flag = 0;
                map[i] = 1;
            } else if (!prev_flag && m > high && map[i - ms] != 2) {
                map[i] = 2;
                stack[top++] = i;
                prev_flag = 1;
            } else
                map[i] = 0;
        }
    }
    const long nb[8] = {-1, 1, -ms - 1, -ms, -ms + 1, ms - 1, ms, ms + 1};
    while (top > 0) {
        const long i = stack[--top];
        for (int k = 0; k < 8; k++)
            if (!map[i + nb[k]]) {
                map[i + nb[k]] = 2;
                stack[top++] = i + nb[k];
            }
    }
    for (long r = 0; r < h; r++)
        for (long c = 0; c < w; c++) edges[r * w + c] = map[(r + 1) * ms + c + 1] == 2 ? 255 : 0;
}

/* Steps 2-3 on the Canny map e (h x w) of the blurred window g whose top-left pixel is
 * (r0, c0) in the frame, masked by `mask` (the frame's wall mask at that pixel, row stride
 * mask_stride): every edge pixel off the window's first and last rows, refined to sub-pixel
 * height by a parabola through |dy| (cv2.Sobel, reflect-101 borders) at the rows above, at
 * and below it, kept if |Y| <= half (the board's columns). Writes at most cap points
 * (row-major order, like cv2.findNonZero); returns how many there are. */
static long edge_points(long h, long w, const uint8_t *e, const uint8_t *mask, long mask_stride, const uint8_t *g,
                        long r0, long c0, double cx, double cy, double half, long cap, float *Y, float *Z,
                        int32_t *col) {
    long n = 0;
    const float fcx = (float)cx, fhalf = (float)half;
    for (long r = 1; r < h - 1; r++)
        for (long c = 0; c < w; c++) {
            if (!e[r * w + c] || !mask[r * mask_stride + c]) continue;
            const float y = fcx - (float)(c + c0);
            if (!(fabsf(y) <= fhalf)) continue;
            const long cl = reflect101(c - 1, w), cr = reflect101(c + 1, w);
            int gx, d0, d1, d2;
            sobel3(g + reflect101(r - 2, h) * w, g + (r - 1) * w, g + r * w, c, cl, cr, &gx, &d0);
            sobel3(g + (r - 1) * w, g + r * w, g + (r + 1) * w, c, cl, cr, &gx, &d1);
            sobel3(g + r * w, g + (r + 1) * w, g + reflect101(r + 2, h) * w, c, cl, cr, &gx, &d2);
            const float g0 = fabsf((float)d0), g1 = fabsf((float)d1), g2 = fabsf((float)d2);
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

/* Step 4's guide: a Huber line through the n points (Y, Z) [px] by iteratively reweighted
 * orthogonal least squares from the unweighted fit (weights 1 within huber_px of the line,
 * huber_px / distance beyond), until the angle moves less than aeps [rad] and the weighted
 * centroid less than reps [px] (at most 30 fits). Writes (angle [rad], Z at Y = 0 [px]) and
 * returns 1; 0 for fewer than two points or a near-vertical line. w: n doubles of scratch. */
static int huber_guide(long n, const float *Y, const float *Z, double huber_px, double reps, double aeps,
                       double *w, double *theta, double *z0) {
    if (n < 2) return 0;
    for (long i = 0; i < n; i++) w[i] = 1.0;
    double phi = 0.0, my = 0.0, mz = 0.0;
    for (int it = 0; it < 30; it++) {
        double sw = 0.0, sy = 0.0, sz = 0.0;
        for (long i = 0; i < n; i++) {
            sw += w[i];
            sy += w[i] * (double)Y[i];
            sz += w[i] * (double)Z[i];
        }
        const double ny = sy / sw, nz = sz / sw;
        double syy = 0.0, szz = 0.0, syz = 0.0;
        for (long i = 0; i < n; i++) {
            const double dy = (double)Y[i] - ny, dz = (double)Z[i] - nz;
            syy += w[i] * dy * dy;
            szz += w[i] * dz * dz;
            syz += w[i] * dy * dz;
        }
        const double nphi = 0.5 * atan2(2.0 * syz, syy - szz);
        const int done = it > 0 && fabs(nphi - phi) < aeps && hypot(ny - my, nz - mz) < reps;
        phi = nphi, my = ny, mz = nz;
        if (done) break;
        const double sp = sin(phi), cp = cos(phi);
        for (long i = 0; i < n; i++) {
            const double d = fabs(cp * ((double)Z[i] - mz) - sp * ((double)Y[i] - my));
            w[i] = d < huber_px ? 1.0 : huber_px / d;
        }
    }
    if (cos(phi) < 1e-6) return 0;
    *theta = phi;
    *z0 = mz - tan(phi) * my;
    return 1;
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

/* z of the polyline (yp, zp: m >= 2 points, yp increasing) at the n points ys, as
 * SurfacePolyline.z_at does it: np.interp inside (its formula and cases exactly), the end
 * segments extended outside. */
static void polyline_at(long m, const double *yp, const double *zp, long n, const double *ys, double *z) {
    const double s0 = (zp[1] - zp[0]) / (yp[1] - yp[0]), s1 = (zp[m - 1] - zp[m - 2]) / (yp[m - 1] - yp[m - 2]);
    long j = 0;
    for (long i = 0; i < n; i++) {
        const double x = ys[i];
        if (isnan(x)) {
            z[i] = x;
        } else if (x < yp[0]) {
            z[i] = zp[0] + s0 * (x - yp[0]);
        } else if (x > yp[m - 1]) {
            z[i] = zp[m - 1] + s1 * (x - yp[m - 1]);
        } else if (x == yp[m - 1]) {
            z[i] = zp[m - 1];
        } else {
            if (x < yp[j]) j = 0;  /* the points need not be sorted: start again */
            while (j < m - 2 && yp[j + 1] <= x) j++;
            if (yp[j] == x) {
                z[i] = zp[j];
            } else {
                const double slope = (zp[j + 1] - zp[j]) / (yp[j + 1] - yp[j]);
                double v = slope * (x - yp[j]) + zp[j];
                if (isnan(v)) {
                    v = slope * (x - yp[j + 1]) + zp[j + 1];
                    if (isnan(v) && zp[j] == zp[j + 1]) v = zp[j];
                }
                z[i] = v;
            }
        }
    }
}

/* The ideal board reading of a polyline surface (floatboard.ideal_board_reading): the surface
 * at the n board-span points ys, then board_fit. z, work: n-sized scratch. */
void ideal_polyline(long m, const double *yp, const double *zp, long n, const double *ys, double board_length_m,
                    double *z, unsigned char *work, double *out) {
    polyline_at(m, yp, zp, n, ys, z);
    board_fit(n, ys, z, board_length_m, work, out);
}

/* Steps 4-5 and the quality measures for the n edge points (Y, Z, col) under the board and
 * the robust guide line (angle tg [rad], Z at Y = 0 zg [px]). Per column the surface is the
 * point nearest the guide and the points within inlier_px of it; their mean height is the
 * column's. Writes out = (theta, z0 [m], points in the fit, points under the fitted board,
 * outlier fraction, coverage, largest jump [px], largest gap / columns) and returns 0, or 1
 * when the board fit has fewer than two columns (out[2] still set). work_*: n-sized scratch. */
static int board_read(long n, const float *Y, const float *Z, const int32_t *col, double tg, double zg, double inlier_px,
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


/* One frame window through the whole pipeline (module comment): the caller fills the
 * settings and sizes the scratch (cosim/sensing/pipeline.py, _CompiledReader). */
typedef struct {
    long h, w, r0, c0;         /* window rows, columns; its top-left pixel in the frame */
    const uint8_t *mask;       /* the frame's wall mask at the window's top-left pixel */
    long mask_stride;          /* row stride of the mask [px] */
    long blur_k;               /* Gaussian kernel size: 1, 3, 5 or 7 */
    double canny_low, canny_high, cx, cy, px_per_m, board_length_m, inlier_px, huber_px, reps, aeps;
    long cap;                  /* capacity of the point arrays (h w) */
    uint8_t *gray, *edges, *map, *extra, *work;
    int32_t *tmp, *mag, *col, *surf_col;
    int16_t *dx, *dy;
    long *stack, *order;
    float *Y, *Z, *r, *surf_r;
    double *wts, *ys, *zs;
} window_reader;

/* Reads the window at img (row stride `stride`) into out = (theta [rad], z at the rod [m],
 * points in the fit, points under the fitted board, outlier fraction, coverage, largest
 * jump [px], largest gap / columns, edge points under the board's columns). Returns 0; 1 when
 * the board fit has fewer than two columns (out[2], out[8] set); 3 when there is no guide
 * line (fewer than two points; out[8] set); 2 out of memory; 4 an unsupported blur size. */
int read_window(window_reader *q, const uint8_t *img, long stride, double *out) {
    if (blur_u8(q->h, q->w, img, stride, q->blur_k, q->tmp, q->gray)) return 4;
    canny_u8(q->h, q->w, q->gray, q->canny_low, q->canny_high, q->dx, q->dy, q->mag, q->map, q->stack, q->edges);
    const double half = 0.5 * q->board_length_m * q->px_per_m;
    long n = edge_points(q->h, q->w, q->edges, q->mask, q->mask_stride, q->gray, q->r0, q->c0, q->cx, q->cy, half,
                         q->cap, q->Y, q->Z, q->col);
    if (n > q->cap) n = q->cap; /* cannot happen: at most one point per pixel */
    for (int k = 0; k < 9; k++) out[k] = k < 2 ? NAN : 0.0;
    out[8] = (double)n;
    double tg, zg;
    if (!huber_guide(n, q->Y, q->Z, q->huber_px, q->reps, q->aeps, q->wts, &tg, &zg)) return 3;
    const int status = board_read(n, q->Y, q->Z, q->col, tg, zg, q->inlier_px, q->px_per_m, q->board_length_m, q->cx,
                                  q->r, q->order, q->ys, q->zs, q->surf_col, q->surf_r, q->extra, q->work, out);
    out[8] = (double)n;
    return status;
}

/* The guide alone (tested against its NumPy twin): returns huber_guide's status, out = (angle, Z0). */
int guide_line(long n, const float *Y, const float *Z, double huber_px, double reps, double aeps, double *w,
               double *out) {
    return huber_guide(n, Y, Z, huber_px, reps, aeps, w, out, out + 1);
}
