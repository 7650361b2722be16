/* bcl: one sub-lattice of a BCC volume (or the one lattice of a CC volume) by number, shared
 * by the filters built from each sub-lattice's own interpolant (tricubic.h, the B-splines,
 * the cosine-weighted ones): a trilinear fetch from it, its trilinear interpolant's exact
 * gradient, and the mean of two sub-lattices' derivatives. Joined after the storage header
 * (Filter.includes); needs bcl_fetch_a / bcl_fetch_b (buffer, BCL_LAYOUT_RG or _CC). */
#ifndef BCL_SUBLATTICE_H
#define BCL_SUBLATTICE_H

/* Floats of a value with its derivatives up to `order` (api.h's layout): 1, 4 or 10. */
#define BCL_DERIVATIVE_FLOATS(order) ((order) == 0 ? 1 : (order) == 1 ? 4 : 10)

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

/* Value and gradient (d[0..3], a-index units) of sub-lattice `lattice`'s trilinear interpolant
 * at r, from 6 linear fetches: per axis the two on the faces of r's cell across that axis
 * (x0 = floor(q) and x0 + 1, q the lattice's own index), whose difference is the exact
 * derivative along it (trilinear is linear along each axis) and, for x, whose blend is the
 * value. Clamp-to-edge makes the two equal beyond the border: derivative 0, as the clamped
 * lattice's. Piecewise trilinear: its gradient jumps across cell faces, no Hessian. */
inline void bcl_trilinear_gradient(BCL_VOLUME_PARAMS, int lattice, float3 r, float *d) {
    float shift = lattice ? 0.5f : 0.0f;
    float x0 = bcl_floor(r.x - shift) + shift, y0 = bcl_floor(r.y - shift) + shift;
    float z0 = bcl_floor(r.z - shift) + shift;
    float fx0 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(x0, r.y, r.z));
    float fx1 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(x0 + 1.0f, r.y, r.z));
    float fy0 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(r.x, y0, r.z));
    float fy1 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(r.x, y0 + 1.0f, r.z));
    float fz0 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(r.x, r.y, z0));
    float fz1 = bcl_fetch_lattice(BCL_VOLUME_ARGS, lattice, (float3)(r.x, r.y, z0 + 1.0f));
    d[0] = mix(fx0, fx1, r.x - x0);
    d[1] = fx1 - fx0;
    d[2] = fy1 - fy0;
    d[3] = fz1 - fz0;
}

/* d = (da + db) / 2 over the n floats of a value and its derivatives (each halved before the
 * sum, as the B-splines' values, so two finite values never overflow). */
inline void bcl_derivatives_mean(int n, const float *da, const float *db, float *d) {
    #pragma unroll
    for (int k = 0; k < n; ++k)
        d[k] = 0.5f * da[k] + 0.5f * db[k];
}
#endif
