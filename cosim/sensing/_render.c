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

/* Liquid coverage of a straight surface: 0.5 - signed pixel distance above the line
 * -sin(t) y + cos(t) z = offset, i.e. y_px sin(t) - z_px cos(t) + (0.5 + offset_px). */
void cover_line(long w, long r0, long r1, long c0, long c1, const float *y_px, const float *row_z_px,
                double sin_t, double cos_t, double off, float *cov) {
    for (long r = r0; r < r1; r++) {
        const float s = (float)sin_t, zc = (float)(-cos_t * (double)row_z_px[r] + off);
        for (long c = c0; c < c1; c++) cov[r * w + c] = clip01(s * y_px[r * w + c] + zc);
    }
}

/* Liquid coverage of a surface z(y) sampled per column (zs_px: surface z * px_per_m of each
 * column): the vertical pixel distance turned into a normal one by the local slope. */
void cover_columns(long w, long r0, long r1, long c0, long c1, const float *zs_px, const float *row_z_px,
                   float *cov) {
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
    for (long r = r0; r < r1; r++) { /* row by row: contiguous writes, vectorised */
        const float z = row_z_px[r];
        for (long c = c0; c < c1; c++) cov[r * w + c] = clip01(top[c] - z * cos_t[c]);
    }
}

/* The frame from the coverage: gray = cov liq_gain + base, then (noisy) lighting gain, a
 * linear ramp, an offset and camera noise (noise: a (h x w) window of a bank with row
 * stride noise_stride), clipped to 0..255 and truncated to uint8. */
void compose(long w, long r0, long r1, long c0, long c1, const float *cov, const float *base,
             const float *liq_gain, int noisy, double gain, double gc, const float *ramp_c, double gr,
             const float *ramp_r, double offset, const float *noise, long noise_stride, unsigned char *out) {
    const float g = (float)gain, a = (float)gc, b = (float)gr, o = (float)offset;
    for (long r = r0; r < r1; r++) {
        const long i0 = r * w;
        const float *nz = noise + r * noise_stride;
        for (long c = c0; c < c1; c++) {
            const long i = i0 + c;
            float v = cov[i] * liq_gain[i] + base[i];
            if (noisy) v = v * g + (a * ramp_c[i] + b * ramp_r[i] + o) + nz[c];
            v = clip(v, 0.0f, 255.0f);
            out[i] = (unsigned char)v;
        }
    }
}
