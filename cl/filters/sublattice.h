/* bcl: one coset of a lattice by number (BCC's sub-lattices a = 0, b = 1; FCC's 0..3; CC's
 * one lattice 0), shared by the filters built from each coset's own interpolant (tricubic.h,
 * the B-splines, the cosine-weighted ones): its trilinear interpolant's exact gradient, and
 * the mean of the cosets' derivatives. Joined after the storage header (Filter.includes);
 * needs bcl_fetch_coset_nearest on buffers, bcl_fetch_coset on images (the RG, RGBA or CC
 * layout). */
#ifndef BCL_SUBLATTICE_H
#define BCL_SUBLATTICE_H

/* Floats of a value with its derivatives up to `order` (api.h's layout): 1, 4 or 10. */
#define BCL_DERIVATIVE_FLOATS(order) ((order) == 0 ? 1 : (order) == 1 ? 4 : 10)

#ifdef BCL_STORAGE_BUFFER
/* Value and gradient (d[0..3], a-index units) of coset s's trilinear interpolant at r (any
 * lattice's coset: its offset from common.h's table, per axis), from the 8 corners of r's
 * cell in the coset's own index (clamped to the plane, as a linear fetch clamps them): the
 * value is their trilinear blend, as a linear fetch computes it, and each derivative the
 * bilinear blend, across the other two axes, of the corners' differences along its axis
 * (trilinear is linear along each axis). On buffers a linear fetch is these 8 loads, so the
 * image path's 6 linear fetches below would be 48: more than central differences' 7 values.
 * Clamp-to-edge makes two corners the same sample beyond the border: derivative 0, as the
 * clamped lattice's. Piecewise trilinear: its gradient jumps across cell faces, no Hessian.
 * s is a constant at every call, so the offsets fold away. */
inline void bcl_trilinear_gradient(BCL_VOLUME_PARAMS, int s, float3 r, float *d) {
    float qx = r.x - bcl_coset_x(s), qy = r.y - bcl_coset_y(s), qz = r.z - bcl_coset_z(s);
    float fx = bcl_floor(qx), fy = bcl_floor(qy), fz = bcl_floor(qz);
    float tx = qx - fx, ty = qy - fy, tz = qz - fz;
    int i = convert_int(fx), j = convert_int(fy), k = convert_int(fz);
#define BCL_CORNER(a, b, c) \
    bcl_fetch_coset_nearest(s, BCL_VOLUME_ARGS, (int3)(i + (a), j + (b), k + (c)))
    float c000 = BCL_CORNER(0, 0, 0), c100 = BCL_CORNER(1, 0, 0);
    float c010 = BCL_CORNER(0, 1, 0), c110 = BCL_CORNER(1, 1, 0);
    float c001 = BCL_CORNER(0, 0, 1), c101 = BCL_CORNER(1, 0, 1);
    float c011 = BCL_CORNER(0, 1, 1), c111 = BCL_CORNER(1, 1, 1);
#undef BCL_CORNER
    /* along x: each row's value and difference; then y within each plane; then z */
    float v00 = mix(c000, c100, tx), v10 = mix(c010, c110, tx);
    float v01 = mix(c001, c101, tx), v11 = mix(c011, c111, tx);
    float v0 = mix(v00, v10, ty), v1 = mix(v01, v11, ty);
    float x0 = mix(c100 - c000, c110 - c010, ty), x1 = mix(c101 - c001, c111 - c011, ty);
    d[0] = mix(v0, v1, tz);
    d[1] = mix(x0, x1, tz);
    d[2] = mix(v10 - v00, v11 - v01, tz);
    d[3] = v1 - v0;
}
#else
/* Value and gradient (d[0..3], a-index units) of coset s's trilinear interpolant at r (any
 * lattice's coset: its offset from common.h's table, per axis), from 6 linear fetches (a
 * texture unit interpolates each): per axis the two on the faces of r's cell across that
 * axis (x0 = floor(q) and x0 + 1, q the coset's own index), whose difference is the exact derivative along it (trilinear is linear
 * along each axis) and, for x, whose blend is the value. Clamp-to-edge makes the two equal
 * beyond the border: derivative 0, as the clamped lattice's. Piecewise trilinear: its
 * gradient jumps across cell faces, no Hessian. s is a constant at every call, so the
 * offsets fold away. */
inline void bcl_trilinear_gradient(BCL_VOLUME_PARAMS, int s, float3 r, float *d) {
    float ox = bcl_coset_x(s), oy = bcl_coset_y(s), oz = bcl_coset_z(s);
    float x0 = bcl_floor(r.x - ox) + ox, y0 = bcl_floor(r.y - oy) + oy;
    float z0 = bcl_floor(r.z - oz) + oz;
    float fx0 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x0, r.y, r.z));
    float fx1 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x0 + 1.0f, r.y, r.z));
    float fy0 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(r.x, y0, r.z));
    float fy1 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(r.x, y0 + 1.0f, r.z));
    float fz0 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(r.x, r.y, z0));
    float fz1 = bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(r.x, r.y, z0 + 1.0f));
    d[0] = mix(fx0, fx1, r.x - x0);
    d[1] = fx1 - fx0;
    d[2] = fy1 - fy0;
    d[3] = fz1 - fz0;
}

#endif

/* d = (da + db) / 2 over the n floats of a value and its derivatives (each halved before the
 * sum, as the B-splines' values, so two finite values never overflow). */
inline void bcl_derivatives_mean(int n, const float *da, const float *db, float *d) {
    #pragma unroll
    for (int k = 0; k < n; ++k)
        d[k] = 0.5f * da[k] + 0.5f * db[k];
}
#endif
