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

/* One x-pair of fetches at (y, z), at x positions p0.x and p1.x weighted g0x and 1 - g0x. */
inline float bcl_tricubic_row(BCL_VOLUME_PARAMS, int lattice, float3 p0, float3 p1, float g0x,
                              float y, float z) {
    return g0x * bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(p0.x, y, z))
         + (1.0f - g0x) * bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(p1.x, y, z));
}

/* Tricubic B-spline of sub-lattice `lattice` at r (a-index units). Its own index is
 * q = r - shift (shift 0 for a, 1/2 for b); the weights come from q, the fetch positions
 * go back to a-index units by + shift. 8 fetches. */
inline float bcl_tricubic(BCL_VOLUME_PARAMS, int lattice, float3 r) {
    float shift = lattice ? 0.5f : 0.0f;
    float3 q = r - shift;
    float3 i = floor(q);
    float3 t = q - i;
    float3 s = 1.0f - t;
    float3 w0 = s * s * s / 6.0f;
    float3 w1 = (3.0f * t * t * t - 6.0f * t * t + 4.0f) / 6.0f;
    float3 w3 = t * t * t / 6.0f;
    float3 g0 = w0 + w1;
    float3 g1 = 1.0f - g0;                      /* w2 + w3: the weights sum to 1 */
    float3 p0 = i - 1.0f + w1 / g0 + shift;     /* fetch positions, a-index units */
    float3 p1 = i + 1.0f + w3 / g1 + shift;
    return g0.z * (g0.y * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, p0, p1, g0.x, p0.y, p0.z)
                   + g1.y * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, p0, p1, g0.x, p1.y, p0.z))
         + g1.z * (g0.y * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, p0, p1, g0.x, p0.y, p1.z)
                   + g1.y * bcl_tricubic_row(BCL_VOLUME_ARGS, lattice, p0, p1, g0.x, p1.y, p1.z));
}
#endif
