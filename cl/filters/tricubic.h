/* bcl: the tricubic B-spline of one sub-lattice from 8 trilinear fetches (Sigg & Hadwiger,
 * GPU Gems 2 ch. 20), shared by bspline_cubic.cl and cwb_cubic.cl. Not a filter itself: the
 * host joins it after the storage header and before a filter that needs it (there is no
 * #include in bcl's programs). Needs bcl_fetch_a / bcl_fetch_b (buffer or BCL_LAYOUT_RG).
 *
 * Per axis, in the sub-lattice's own index q: i = floor(q), t = q - i, the cubic B-spline
 * weights of samples i-1 .. i+2 are w0..w3; the pairs (i-1, i) and (i+1, i+2) are each one
 * linear fetch, at i - 1 + w1/g0 and i + 1 + w3/g1, weighted g0 = w0 + w1 and g1 = w2 + w3
 * (both >= 1/6, so the divisions are safe). A trilinear fetch clamps each corner, so this
 * equals the 4x4x4 B-spline sum over clamped (clamp-to-edge) neighbour indices. */
#ifndef BCL_TRICUBIC_H
#define BCL_TRICUBIC_H

/* A trilinear fetch from sub-lattice `lattice` (0 = a, 1 = b) at r in a-index units. Called
 * with a constant, so the choice folds away; both read the same sampler (no PoCL crash). */
#ifdef BCL_LAYOUT_CC
inline float bcl_fetch_lattice(BCL_VOLUME_PARAMS, int lattice, float3 r) {
    return bcl_fetch_a(BCL_VOLUME_ARGS, r);   /* a CC image has one lattice */
}
#else
inline float bcl_fetch_lattice(BCL_VOLUME_PARAMS, int lattice, float3 r) {
    return lattice ? bcl_fetch_b(BCL_VOLUME_ARGS, r) : bcl_fetch_a(BCL_VOLUME_ARGS, r);
}
#endif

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
#endif
