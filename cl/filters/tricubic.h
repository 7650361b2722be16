/* bcl: the tricubic B-spline of one sub-lattice from 8 trilinear fetches (Sigg & Hadwiger,
 * GPU Gems 2 ch. 20), shared by bspline_cubic.cl and cwb_cubic.cl. Not a filter itself: the
 * host joins it after the storage header and before a filter that needs it (there is no
 * #include in bcl's programs). Needs bcl_fetch_a / bcl_fetch_b (buffer or BCL_LAYOUT_RG).
 *
 * Per axis, in the sub-lattice's own index q: i = floor(q), t = q - i, the cubic B-spline
 * weights of samples i-1 .. i+2 are w0..w3; the pairs (i-1, i) and (i+1, i+2) are each one
 * linear fetch, at i - 1 + w1/g0 and i + 1 + w3/g1, weighted g0 = w0 + w1 and g1 = w2 + w3
 * (both >= 1/6, so the divisions are safe). A trilinear fetch clamps each corner, so this
 * equals the 4x4x4 B-spline sum over clamped (clamp-to-edge) neighbour indices. Joined after
 * sublattice.h (bcl_fetch_lattice). The derivatives use the same construction with each
 * axis's derivative weights (bcl_cubic_taps_at). */
#ifndef BCL_TRICUBIC_H
#define BCL_TRICUBIC_H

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

/* One x-pair of fetches at (y, z), at x positions x0 and x1 weighted g0x and 1 - g0x. */
inline float bcl_tricubic_row(BCL_VOLUME_PARAMS, int lattice, float x0, float x1, float g0x,
                              float y, float z) {
    return g0x * bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(x0, y, z))
         + (1.0f - g0x) * bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(x1, y, z));
}

/* Tricubic B-spline of sub-lattice `lattice` at r (a-index units). Its own index is
 * q = r - shift (shift 0 for a, 1/2 for b); the weights come from q, the fetch positions
 * go back to a-index units by + shift. 8 fetches. */
inline float bcl_tricubic(BCL_VOLUME_PARAMS, int lattice, float3 r) {
    float shift = lattice ? 0.5f : 0.0f;
    float x0, x1, gx, y0, y1, gy, z0, z1, gz;
    bcl_cubic_axis(r.x - shift, shift, &x0, &x1, &gx);
    bcl_cubic_axis(r.y - shift, shift, &y0, &y1, &gy);
    bcl_cubic_axis(r.z - shift, shift, &z0, &z1, &gz);
    return gz * (gy * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, x0, x1, gx, y0, z0)
                 + (1.0f - gy) * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, x0, x1, gx, y1, z0))
         + (1.0f - gz) * (gy * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, x0, x1, gx, y0, z1)
                 + (1.0f - gy) * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, x0, x1, gx, y1, z1));
}

/* One axis's linear fetches for the k-th derivative (k = 0, 1, 2) of the cubic B-spline along
 * it: n positions p (a-index units) and weights w. k = 0: the value's pair (bcl_cubic_axis).
 * k = 1: the derivative weights w0' = -(1-t)^2/2, w1' = (3t^2 - 4t)/2 (both <= 0),
 * w2' = (1-t)(3t+1)/2, w3' = t^2/2 (both >= 0): each pair has one sign, so it is one linear
 * fetch at i - 1 + w1'/g0 and i + 1 + w3'/g1, weighted g0 = w0' + w1' = t^2 - t - 1/2 (in
 * [-3/4, -1/2]: the division is safe) and g1 = -g0 (Sigg & Hadwiger). k = 2: the second
 * derivative is the linear interpolant of the second differences, c_(i-1) - 2 c_i + c_(i+1)
 * blended with the next by t: three linear fetches at q - 1, q, q + 1 weighted 1, -2, 1. */
typedef struct {
    float p[3], w[3];
    int n;
} bcl_cubic_taps;

inline bcl_cubic_taps bcl_cubic_taps_at(float q, float shift, int k) {
    bcl_cubic_taps a;
    if (k == 0) {
        bcl_cubic_axis(q, shift, &a.p[0], &a.p[1], &a.w[0]);
        a.w[1] = 1.0f - a.w[0];
        a.n = 2;
    } else if (k == 1) {
        float i = bcl_floor(q);
        float t = q - i;
        float g0 = t * t - t - 0.5f;
        a.p[0] = i - 1.0f + 0.5f * (3.0f * t * t - 4.0f * t) / g0 + shift;
        a.p[1] = i + 1.0f + 0.5f * t * t / -g0 + shift;
        a.w[0] = g0;
        a.w[1] = -g0;
        a.n = 2;
    } else {
        a.p[0] = q - 1.0f + shift;
        a.p[1] = q + shift;
        a.p[2] = q + 1.0f + shift;
        a.w[0] = 1.0f;
        a.w[1] = -2.0f;
        a.w[2] = 1.0f;
        a.n = 3;
    }
    return a;
}

/* The tensor product of three axes' taps: one partial derivative of the sub-lattice's tricubic
 * B-spline, from x.n * y.n * z.n linear fetches. */
inline float bcl_tricubic_taps(BCL_VOLUME_PARAMS, int lattice, bcl_cubic_taps x,
                               bcl_cubic_taps y, bcl_cubic_taps z) {
    float sum = 0.0f;
    #pragma unroll
    for (int c = 0; c < z.n; ++c) {
        #pragma unroll
        for (int b = 0; b < y.n; ++b) {
            float row = 0.0f;
            #pragma unroll
            for (int a = 0; a < x.n; ++a)
                row += x.w[a] * bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice,
                                                  (float3)(x.p[a], y.p[b], z.p[c]));
            sum += z.w[c] * y.w[b] * row;
        }
    }
    return sum;
}

/* Value and derivatives up to `order` (1: d[0..3], 2: d[0..9], the layout of api.h) of
 * sub-lattice `lattice`'s tricubic B-spline at r (a-index units): 8 fetches for the value, 8
 * for each first and mixed second derivative, 12 for each pure second one (32 or 92). */
inline void bcl_tricubic_derivatives(BCL_VOLUME_PARAMS, int lattice, float3 r, int order,
                                     float *d) {
    float shift = lattice ? 0.5f : 0.0f;
    bcl_cubic_taps x[3], y[3], z[3];
    #pragma unroll
    for (int k = 0; k <= order; ++k) {
        x[k] = bcl_cubic_taps_at(r.x - shift, shift, k);
        y[k] = bcl_cubic_taps_at(r.y - shift, shift, k);
        z[k] = bcl_cubic_taps_at(r.z - shift, shift, k);
    }
    d[0] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[0], z[0]);
    d[1] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[1], y[0], z[0]);
    d[2] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[1], z[0]);
    d[3] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[0], z[1]);
    if (order >= 2) {
        d[4] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[2], y[0], z[0]);
        d[5] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[2], z[0]);
        d[6] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[0], z[2]);
        d[7] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[1], y[1], z[0]);
        d[8] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[1], y[0], z[1]);
        d[9] = bcl_tricubic_taps(BCL_VOLUME_ARGS, lattice, x[0], y[1], z[1]);
    }
}
#endif
