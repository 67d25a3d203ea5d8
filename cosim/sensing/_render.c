/* The virtual camera's per-pixel arithmetic in C (cosim/sensing/render.py holds the drawing
 * conventions, its NumPy twin and the documentation; this file is its compiled path).
 *
 * Frames are row-major (h rows, w columns). Pixel quantities of the renderer, float32:
 * y_px (h x w) = y * px_per_m of each pixel, row_z_px (h) = z * px_per_m of each row,
 * base (h x w) = gray of the empty tank, liq_gain (h x w) = gray change where liquid covers.
 * Every function works on the window rows r0..r1-1, columns c0..c1-1 of the full-size arrays
 * (row stride w) and leaves the other pixels alone: a pixel is the same whichever window is
 * drawn (the image pipeline reads only the part of the frame the surface can be in).
 */
#include <math.h>

/* ternaries, not fminf/fmaxf: without -ffast-math those are libm calls per pixel */
static inline float clip(float v, float lo, float hi) {
    v = v > lo ? v : lo;
    return v < hi ? v : hi;
}
static inline float clip01(float v) { return clip(v, 0.0f, 1.0f); }

/* One window of the frame: where to draw and the renderer's per-pixel tables (set once per
 * window by cosim/sensing/render.py). */
typedef struct {
    long w, r0, r1, c0, c1;        /* row stride [px]; window rows r0..r1-1, columns c0..c1-1 */
    const float *y_px, *row_z_px;  /* h x w y * px_per_m of each pixel; h z * px_per_m of each row */
    const float *base, *liq_gain;  /* h x w gray of the empty tank; gray change where liquid covers */
    const float *ramp_c, *ramp_r;  /* h x w lighting ramps, -1..1 across and down */
    const double *col_y_m;         /* w: y [m] of each column */
    double px_per_m;
    float *cov, *zs_px;            /* h x w coverage; w surface height * px_per_m of each column */
    unsigned char *out;            /* h x w frame */
} painter;

/* Liquid coverage of a straight surface: 0.5 - signed pixel distance above the line
 * -sin(t) y + cos(t) z = offset, i.e. y_px sin(t) - z_px cos(t) + (0.5 + offset_px). */
void paint_line(const painter *p, double sin_t, double cos_t, double off) {
    const long w = p->w, c0 = p->c0, c1 = p->c1;
    const float s = (float)sin_t;
    for (long r = p->r0; r < p->r1; r++) {
        const float zc = (float)(-cos_t * (double)p->row_z_px[r] + off);
        const float *restrict y = p->y_px + r * w;
        float *restrict cov = p->cov + r * w;
        for (long c = c0; c < c1; c++) cov[c] = clip01(s * y[c] + zc);
    }
}

/* Liquid coverage of a surface z(y) given per column in p->zs_px (columns c0-1..c1 at least):
 * the vertical pixel distance turned into a normal one by the local slope. */
void paint_columns(const painter *p) {
    const long w = p->w, c0 = p->c0, c1 = p->c1;
    const float *zs_px = p->zs_px;
    float cos_t[4096], top[4096]; /* w <= 4096 (RenderConfig) */
    if (w > 4096) return;
    for (long c = c0; c < c1; c++) { /* the slope from the neighbours, inside the window or not */
        float slope;
        if (w < 2) slope = 0.0f;
        else if (c == 0) slope = zs_px[1] - zs_px[0];
        else if (c == w - 1) slope = zs_px[w - 1] - zs_px[w - 2];
        else slope = 0.5f * (zs_px[c + 1] - zs_px[c - 1]);
        cos_t[c] = 1.0f / sqrtf(1.0f + slope * slope);
        top[c] = zs_px[c] * cos_t[c] + 0.5f;
    }
    for (long r = p->r0; r < p->r1; r++) { /* row by row: contiguous writes, vectorised */
        const float z = p->row_z_px[r];
        float *restrict cov = p->cov + r * w;
        for (long c = c0; c < c1; c++) cov[c] = clip01(top[c] - z * cos_t[c]);
    }
}

/* The surface z(y) through n >= 2 points (y strictly increasing) at column c's y, as
 * SurfacePolyline.z_at: np.interp inside, the end segments extended outside. */
static double polyline_z(long n, const double *y, const double *z, double x) {
    if (x < y[0]) return z[0] + (z[1] - z[0]) / (y[1] - y[0]) * (x - y[0]);
    if (x > y[n - 1]) return z[n - 1] + (z[n - 1] - z[n - 2]) / (y[n - 1] - y[n - 2]) * (x - y[n - 1]);
    if (x == y[n - 1]) return z[n - 1];
    long lo = 0, hi = n - 1; /* y[lo] <= x < y[hi] */
    while (hi - lo > 1) {
        const long mid = (lo + hi) / 2;
        if (y[mid] <= x) lo = mid;
        else hi = mid;
    }
    if (x == y[lo]) return z[lo];
    return (z[lo + 1] - z[lo]) / (y[lo + 1] - y[lo]) * (x - y[lo]) + z[lo];
}

/* Coverage of a polyline surface (paint_columns on its heights at the window's columns and
 * their neighbours). */
void paint_polyline(const painter *p, long n, const double *y, const double *z) {
    const long lo = p->c0 > 0 ? p->c0 - 1 : 0, hi = p->c1 < p->w ? p->c1 : p->w - 1;
    for (long c = lo; c <= hi; c++) p->zs_px[c] = (float)(polyline_z(n, y, z, p->col_y_m[c]) * p->px_per_m);
    paint_columns(p);
}

/* The frame from the coverage cov (h x w): gray = cov liq_gain + base, then, if light[0] != 0
 * (noisy), lighting gain light[1], a linear ramp light[2] ramp_c + light[3] ramp_r, an offset
 * light[4] and camera noise (noise: a (h x w) window of a bank with row stride noise_stride),
 * clipped to 0..255 and truncated to uint8. */
void paint_frame(const painter *p, const float *cov, const double *light, const float *noise, long noise_stride) {
    const long w = p->w, c0 = p->c0, c1 = p->c1;
    const float g = (float)light[1], a = (float)light[2], b = (float)light[3], o = (float)light[4];
    for (long r = p->r0; r < p->r1; r++) {
        const long i0 = r * w;
        const float *restrict cv = cov + i0, *restrict lg = p->liq_gain + i0, *restrict bs = p->base + i0;
        unsigned char *restrict out = p->out + i0;
        if (light[0] != 0.0) { /* noisy; two loops without a branch inside: both vectorise */
            const float *restrict rc = p->ramp_c + i0, *restrict rr = p->ramp_r + i0;
            const float *restrict nz = noise + r * noise_stride;
            for (long c = c0; c < c1; c++)
                out[c] = (unsigned char)clip((cv[c] * lg[c] + bs[c]) * g + (a * rc[c] + b * rr[c] + o) + nz[c], 0.0f,
                                             255.0f);
        } else
            for (long c = c0; c < c1; c++) out[c] = (unsigned char)clip(cv[c] * lg[c] + bs[c], 0.0f, 255.0f);
    }
}
