/* bcl: the tricubic B-spline of one coset, on images from 8 trilinear fetches (Sigg &
 * Hadwiger, GPU Gems 2 ch. 20), on buffers from its 64 nearest samples; shared by
 * bspline_cubic.cl, cwb_cubic.cl, cc_tricubic.cl, fcc_tricubic.cl and fcc_cwb_cubic.cl.
 * Not a filter itself: the host joins it after the storage header and before
 * a filter that needs it (there is no #include in bcl's programs). The coset s is any of the
 * lattice's (common.h's table: BCC a = 0, b = 1; FCC 0..3; CC 0), read by bcl_fetch_coset at
 * its offset (bcl_coset_x/y/z), so one helper serves every lattice.
 *
 * Per axis, in the sub-lattice's own index q: i = floor(q), t = q - i, the cubic B-spline
 * weights of samples i-1 .. i+2 are w0..w3; the pairs (i-1, i) and (i+1, i+2) are each one
 * linear fetch, at i - 1 + w1/g0 and i + 1 + w3/g1, weighted g0 = w0 + w1 and g1 = w2 + w3
 * (both >= 1/6, so the divisions are safe). A trilinear fetch clamps each corner, so this
 * equals the 4x4x4 B-spline sum over clamped (clamp-to-edge) neighbour indices. The
 * derivatives use the same construction with each axis's derivative weights on images
 * (bcl_cubic_taps). On buffers, where a linear fetch is 8 loads of its own, the value and
 * the derivatives are that 4x4x4 sum itself (bcl_cubic_weights_at): 64 reads per coset,
 * the same samples with their indices and clamps shared. */
#ifndef BCL_TRICUBIC_H
#define BCL_TRICUBIC_H

#ifdef BCL_STORAGE_BUFFER
/* On buffers a linear fetch is 8 loads, so the 32 (92) linear fetches of the image path
 * below would be 256 (736) loads per coset: a loop holding two such cosets stays scalar on
 * CPUs (LLVM gives up proving that many accesses apart). The 4 x 4 x 4 samples around r are
 * 64 loads, and give the value and every derivative at once: per axis the cubic B-spline's
 * weights of samples i-1 .. i+2 for the value, the first and the second derivative, then
 * the tensor product, one axis at a time (x within each row, y within each plane, z). Equal
 * in exact arithmetic to the linear-fetch form (a clamped linear fetch is the clamped
 * samples' blend). */
typedef struct {
    float w0, w1, w2, w3;   /* the value's weights, samples i-1 .. i+2 */
    float d0, d1, d2, d3;   /* the first derivative's */
    float e0, e1, e2, e3;   /* the second derivative's */
} bcl_cubic_weights;

/* The three sets of weights at t = q - floor(q) in [0, 1). */
inline void bcl_cubic_weights_at(float t, bcl_cubic_weights *w) {
    float s = 1.0f - t, tt = t * t;
    w->w0 = s * s * s / 6.0f;
    w->w1 = (3.0f * tt * t - 6.0f * tt + 4.0f) / 6.0f;
    w->w2 = (-3.0f * tt * t + 3.0f * tt + 3.0f * t + 1.0f) / 6.0f;
    w->w3 = tt * t / 6.0f;
    w->d0 = -0.5f * s * s;
    w->d1 = 0.5f * (3.0f * tt - 4.0f * t);
    w->d2 = 0.5f * s * (3.0f * t + 1.0f);
    w->d3 = 0.5f * tt;
    w->e0 = s;
    w->e1 = 3.0f * t - 2.0f;
    w->e2 = 1.0f - 3.0f * t;
    w->e3 = t;
}

/* c0..c3 (samples i-1 .. i+2 along one axis) weighted by each set: value *v, first *d,
 * second derivative *e (an unused one folds away). */
inline void bcl_cubic_weigh(const bcl_cubic_weights *w, float c0, float c1, float c2, float c3,
                            float *v, float *d, float *e) {
    *v = w->w0 * c0 + w->w1 * c1 + w->w2 * c2 + w->w3 * c3;
    *d = w->d0 * c0 + w->d1 * c1 + w->d2 * c2 + w->d3 * c3;
    *e = w->e0 * c0 + w->e1 * c1 + w->e2 * c2 + w->e3 * c3;
}

/* Row (j, k) of coset s (its own index), samples i-1 .. i+2 along x, weighted by wx. */
inline void bcl_cubic_row(BCL_VOLUME_PARAMS, int s, int i, int j, int k,
                          const bcl_cubic_weights *wx, float *v, float *d, float *e) {
    bcl_cubic_weigh(wx, bcl_fetch_coset_nearest(s, BCL_VOLUME_ARGS, (int3)(i - 1, j, k)),
                    bcl_fetch_coset_nearest(s, BCL_VOLUME_ARGS, (int3)(i, j, k)),
                    bcl_fetch_coset_nearest(s, BCL_VOLUME_ARGS, (int3)(i + 1, j, k)),
                    bcl_fetch_coset_nearest(s, BCL_VOLUME_ARGS, (int3)(i + 2, j, k)), v, d, e);
}

/* Plane k's sums over rows j-1 .. j+2: of the value (v) and of its derivatives d/dx (x),
 * d/dy (y), d2/dx2 (xx), d2/dy2 (yy), d2/dxdy (xy) within the plane. */
typedef struct {
    float v, x, y, xx, yy, xy;
} bcl_cubic_plane;

inline void bcl_cubic_plane_at(BCL_VOLUME_PARAMS, int s, int i, int j, int k,
                               const bcl_cubic_weights *wx, const bcl_cubic_weights *wy,
                               bcl_cubic_plane *p) {
    float v0, v1, v2, v3, d0, d1, d2, d3, e0, e1, e2, e3, unused;
    bcl_cubic_row(BCL_VOLUME_ARGS, s, i, j - 1, k, wx, &v0, &d0, &e0);
    bcl_cubic_row(BCL_VOLUME_ARGS, s, i, j, k, wx, &v1, &d1, &e1);
    bcl_cubic_row(BCL_VOLUME_ARGS, s, i, j + 1, k, wx, &v2, &d2, &e2);
    bcl_cubic_row(BCL_VOLUME_ARGS, s, i, j + 2, k, wx, &v3, &d3, &e3);
    bcl_cubic_weigh(wy, v0, v1, v2, v3, &p->v, &p->y, &p->yy);
    bcl_cubic_weigh(wy, d0, d1, d2, d3, &p->x, &p->xy, &unused);
    bcl_cubic_weigh(wy, e0, e1, e2, e3, &p->xx, &unused, &unused);
}

/* The cell of coset s around r (a-index units): its corner (i, j, k) in the coset's own
 * index, and each axis's weights at r's place in it. */
inline void bcl_cubic_cell(int s, float3 r, int *i, int *j, int *k, bcl_cubic_weights *wx,
                           bcl_cubic_weights *wy, bcl_cubic_weights *wz) {
    float qx = r.x - bcl_coset_x(s), qy = r.y - bcl_coset_y(s), qz = r.z - bcl_coset_z(s);
    float fx = bcl_floor(qx), fy = bcl_floor(qy), fz = bcl_floor(qz);
    *i = convert_int(fx);
    *j = convert_int(fy);
    *k = convert_int(fz);
    bcl_cubic_weights_at(qx - fx, wx);
    bcl_cubic_weights_at(qy - fy, wy);
    bcl_cubic_weights_at(qz - fz, wz);
}

/* Value and derivatives up to `order` (1: d[0..3], 2: d[0..9], the layout of api.h) of
 * coset s's tricubic B-spline at r (a-index units), from its 64 nearest samples. */
inline void bcl_tricubic_derivatives(BCL_VOLUME_PARAMS, int s, float3 r, int order,
                                     float *d) {
    int i, j, k;
    bcl_cubic_weights wx, wy, wz;
    bcl_cubic_cell(s, r, &i, &j, &k, &wx, &wy, &wz);
    bcl_cubic_plane p0, p1, p2, p3;
    bcl_cubic_plane_at(BCL_VOLUME_ARGS, s, i, j, k - 1, &wx, &wy, &p0);
    bcl_cubic_plane_at(BCL_VOLUME_ARGS, s, i, j, k, &wx, &wy, &p1);
    bcl_cubic_plane_at(BCL_VOLUME_ARGS, s, i, j, k + 1, &wx, &wy, &p2);
    bcl_cubic_plane_at(BCL_VOLUME_ARGS, s, i, j, k + 2, &wx, &wy, &p3);
    float zz, xz, yz, xx, yy, xy, unused;
    bcl_cubic_weigh(&wz, p0.v, p1.v, p2.v, p3.v, &d[0], &d[3], &zz);
    bcl_cubic_weigh(&wz, p0.x, p1.x, p2.x, p3.x, &d[1], &xz, &unused);
    bcl_cubic_weigh(&wz, p0.y, p1.y, p2.y, p3.y, &d[2], &yz, &unused);
    if (order >= 2) {
        bcl_cubic_weigh(&wz, p0.xx, p1.xx, p2.xx, p3.xx, &xx, &unused, &unused);
        bcl_cubic_weigh(&wz, p0.yy, p1.yy, p2.yy, p3.yy, &yy, &unused, &unused);
        bcl_cubic_weigh(&wz, p0.xy, p1.xy, p2.xy, p3.xy, &xy, &unused, &unused);
        d[4] = xx; d[5] = yy; d[6] = zz; d[7] = xy; d[8] = xz; d[9] = yz;
    }
}

/* Row (j, k) of coset s's samples i-1 .. i+2 along x, weighted by the value's weights
 * (bcl_cubic_row; the derivatives' sums fold away where the build optimizes). */
inline float bcl_cubic_row_value(BCL_VOLUME_PARAMS, int s, int i, int j, int k,
                                 const bcl_cubic_weights *wx) {
    float v, d, e;
    bcl_cubic_row(BCL_VOLUME_ARGS, s, i, j, k, wx, &v, &d, &e);
    return v;
}

/* Tricubic B-spline of coset s at r (a-index units) on buffers: its 64 nearest samples,
 * weighed as the derivatives above weigh them for the value. Equal in exact arithmetic to
 * the 8 linear fetches of images, and faster on buffers (docs/performance.md, "Tricubic
 * filters on buffers"): those 8 fetches read the same 64 samples, each clamping and
 * indexing its own 8. The 16 rows are a loop, unrolled where the build optimizes: written
 * out, an unoptimized build (the tests': -cl-opt-disable) took PoCL 27 s instead of 3 to
 * compile at the first frame of a render program. */
inline float bcl_tricubic(BCL_VOLUME_PARAMS, int s, float3 r) {
    int i, j, k;
    bcl_cubic_weights wx, wy, wz;
    bcl_cubic_cell(s, r, &i, &j, &k, &wx, &wy, &wz);
    float by[4] = {wy.w0, wy.w1, wy.w2, wy.w3}, bz[4] = {wz.w0, wz.w1, wz.w2, wz.w3};
    float sum = 0.0f;
#pragma unroll
    for (int c = 0; c < 4; ++c) {
        float plane = 0.0f;
#pragma unroll
        for (int b = 0; b < 4; ++b)
            plane += by[b] * bcl_cubic_row_value(BCL_VOLUME_ARGS, s, i, j - 1 + b, k - 1 + c, &wx);
        sum += bz[c] * plane;
    }
    return sum;
}
#else
/* Images: Sigg & Hadwiger's linear fetches. (This branch comes last: bcl/kernels/opcount.py
 * reads every definition, the last of a name winning, and Table 1 counts the image path.) */

/* One axis: from the sub-lattice's own index q, the two fetch positions p0, p1 in a-index
 * units (+ shift) and the weight g0 of the first (the second's is 1 - g0). */
inline void bcl_cubic_axis(float q, float shift, float *p0, float *p1, float *g0) {
    float i = bcl_floor(q);
    float t = q - i;
    float s = 1.0f - t;
    float w0 = s * s * s / 6.0f;
    float w1 = (3.0f * t * t * t - 6.0f * t * t + 4.0f) / 6.0f;
    float w3 = t * t * t / 6.0f;
    float g = w0 + w1;
    *g0 = g;
    *p0 = i - 1.0f + w1 / g + shift;
    *p1 = i + 1.0f + w3 / (1.0f - g) + shift;   /* 1 - g = w2 + w3: the weights sum to 1 */
}

/* One x-pair of fetches of coset s at (y, z), at x positions x0 and x1 weighted g0x and
 * 1 - g0x. */
inline float bcl_tricubic_row(BCL_VOLUME_PARAMS, int s, float x0, float x1, float g0x,
                              float y, float z) {
    return g0x * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x0, y, z))
         + (1.0f - g0x) * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x1, y, z));
}

/* One axis's linear fetches for the k-th derivative (k = 0, 1, 2) of the cubic B-spline along
 * it: positions p0, p1 (and p2 for k = 2; else 0) in a-index units, weights w0, w1 (w2). k = 0: the value's pair
 * (bcl_cubic_axis). k = 1: the derivative weights w0' = -(1-t)^2/2, w1' = (3t^2 - 4t)/2 (both
 * <= 0), w2' = (1-t)(3t+1)/2, w3' = t^2/2 (both >= 0): each pair has one sign, so it is one
 * linear fetch at i - 1 + w1'/g0 and i + 1 + w3'/g1, weighted g0 = w0' + w1' = t^2 - t - 1/2
 * (in [-3/4, -1/2]: the division is safe) and g1 = -g0 (Sigg & Hadwiger). k = 2: the second
 * derivative is the linear interpolant of the second differences, c_(i-1) - 2 c_i + c_(i+1)
 * blended with the next by t: three linear fetches at q - 1, q, q + 1 weighted 1, -2, 1.
 * k is a constant at every call, so the branches fold away. Scalars throughout: with arrays
 * (or a struct of them) and loops over the taps the sampling loop stayed scalar. */
inline void bcl_cubic_taps(float q, float shift, int k, float *p0, float *p1, float *p2,
                           float *w0, float *w1, float *w2) {
    *p2 = 0.0f;
    *w2 = 0.0f;
    if (k == 0) {
        bcl_cubic_axis(q, shift, p0, p1, w0);
        *w1 = 1.0f - *w0;
    } else if (k == 1) {
        float i = bcl_floor(q);
        float t = q - i;
        float g0 = t * t - t - 0.5f;
        *p0 = i - 1.0f + 0.5f * (3.0f * t * t - 4.0f * t) / g0 + shift;
        *p1 = i + 1.0f + 0.5f * t * t / -g0 + shift;
        *w0 = g0;
        *w1 = -g0;
    } else {
        *p0 = q - 1.0f + shift;
        *p1 = q + shift;
        *p2 = q + 1.0f + shift;
        *w0 = 1.0f;
        *w1 = -2.0f;
        *w2 = 1.0f;
    }
}

/* The taps along x at (y, z): 2 fetches, 3 for k = 2. */
inline float bcl_tricubic_line(BCL_VOLUME_PARAMS, int s, int k, float x0, float x1,
                               float x2, float a0, float a1, float a2, float y, float z) {
    float sum = a0 * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x0, y, z))
              + a1 * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x1, y, z));
    return k == 2 ? sum + a2 * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x2, y, z)) : sum;
}

/* The partial derivative of order (kx, ky, kz) of coset s's tricubic B-spline at r (a-index
 * units): the tensor product of the three axes' taps, 8 or 12 linear fetches. */
inline float bcl_tricubic_partial(BCL_VOLUME_PARAMS, int s, float3 r, int kx, int ky,
                                  int kz) {
    float ox = bcl_coset_x(s), oy = bcl_coset_y(s), oz = bcl_coset_z(s);
    float x0, x1, x2, a0, a1, a2, y0, y1, y2, b0, b1, b2, z0, z1, z2, c0, c1, c2;
    bcl_cubic_taps(r.x - ox, ox, kx, &x0, &x1, &x2, &a0, &a1, &a2);
    bcl_cubic_taps(r.y - oy, oy, ky, &y0, &y1, &y2, &b0, &b1, &b2);
    bcl_cubic_taps(r.z - oz, oz, kz, &z0, &z1, &z2, &c0, &c1, &c2);
#define BCL_LINE(y, z) bcl_tricubic_line(BCL_VOLUME_ARGS, s, kx, x0, x1, x2, a0, a1, a2, y, z)
#define BCL_PLANE(z) (b0 * BCL_LINE(y0, z) + b1 * BCL_LINE(y1, z) \
                      + (ky == 2 ? b2 * BCL_LINE(y2, z) : 0.0f))
    float sum = c0 * BCL_PLANE(z0) + c1 * BCL_PLANE(z1) + (kz == 2 ? c2 * BCL_PLANE(z2) : 0.0f);
#undef BCL_PLANE
#undef BCL_LINE
    return sum;
}

/* Tricubic B-spline of coset s at r (a-index units) on images. Its own index is q = r -
 * offset, per axis (BCC's b: 1/2 on every axis; FCC's cosets: 0 or 1/2 by axis); the weights
 * come from q, the fetch positions go back to a-index units by + offset. 8 fetches. */
inline float bcl_tricubic(BCL_VOLUME_PARAMS, int s, float3 r) {
    float ox = bcl_coset_x(s), oy = bcl_coset_y(s), oz = bcl_coset_z(s);
    float x0, x1, gx, y0, y1, gy, z0, z1, gz;
    bcl_cubic_axis(r.x - ox, ox, &x0, &x1, &gx);
    bcl_cubic_axis(r.y - oy, oy, &y0, &y1, &gy);
    bcl_cubic_axis(r.z - oz, oz, &z0, &z1, &gz);
    return gz * (gy * bcl_tricubic_row(BCL_VOLUME_ARGS, s, x0, x1, gx, y0, z0)
                 + (1.0f - gy) * bcl_tricubic_row(BCL_VOLUME_ARGS, s, x0, x1, gx, y1, z0))
         + (1.0f - gz) * (gy * bcl_tricubic_row(BCL_VOLUME_ARGS, s, x0, x1, gx, y0, z1)
                 + (1.0f - gy) * bcl_tricubic_row(BCL_VOLUME_ARGS, s, x0, x1, gx, y1, z1));
}

/* Value and derivatives up to `order` (1: d[0..3], 2: d[0..9], the layout of api.h) of
 * coset s's tricubic B-spline at r (a-index units): 8 fetches for the value, 8
 * for each first and mixed second derivative, 12 for each pure second one (32 or 92). */
inline void bcl_tricubic_derivatives(BCL_VOLUME_PARAMS, int s, float3 r, int order,
                                     float *d) {
    d[0] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 0, 0);
    d[1] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 1, 0, 0);
    d[2] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 1, 0);
    d[3] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 0, 1);
    if (order >= 2) {
        d[4] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 2, 0, 0);
        d[5] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 2, 0);
        d[6] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 0, 2);
        d[7] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 1, 1, 0);
        d[8] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 1, 0, 1);
        d[9] = bcl_tricubic_partial(BCL_VOLUME_ARGS, s, r, 0, 1, 1);
    }
}
#endif
#endif
