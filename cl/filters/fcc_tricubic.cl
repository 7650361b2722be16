/* FCC tricubic B-spline: the mean of the four cosets' tricubic B-splines, each from 8
 * trilinear fetches (Sigg & Hadwiger: the per-axis weights and positions of tricubic.h's
 * bcl_cubic_axis, joined before this file: Filter.includes): 32 fetches. Coset s's own index
 * is q = r - offset; its fetches go back to a-index units by + offset. Each coset's term is
 * a quarter before the sum (no overflow to inf within float32). */
inline float bcl_fcc_cubic_row(int s, BCL_VOLUME_PARAMS, float x0, float x1, float g0x,
                               float y, float z) {
    return g0x * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x0, y, z))
         + (1.0f - g0x) * bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x1, y, z));
}

inline float bcl_fcc_cubic_coset(int s, BCL_VOLUME_PARAMS, float3 r) {
    float ox = bcl_coset_x(s), oy = bcl_coset_y(s), oz = bcl_coset_z(s);
    float x0, x1, gx, y0, y1, gy, z0, z1, gz;
    bcl_cubic_axis(r.x - ox, ox, &x0, &x1, &gx);
    bcl_cubic_axis(r.y - oy, oy, &y0, &y1, &gy);
    bcl_cubic_axis(r.z - oz, oz, &z0, &z1, &gz);
    return gz * (gy * bcl_fcc_cubic_row(s, BCL_VOLUME_ARGS, x0, x1, gx, y0, z0)
                 + (1.0f - gy) * bcl_fcc_cubic_row(s, BCL_VOLUME_ARGS, x0, x1, gx, y1, z0))
         + (1.0f - gz) * (gy * bcl_fcc_cubic_row(s, BCL_VOLUME_ARGS, x0, x1, gx, y0, z1)
                 + (1.0f - gy) * bcl_fcc_cubic_row(s, BCL_VOLUME_ARGS, x0, x1, gx, y1, z1));
}

float bcl_fcc_tricubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.25f * bcl_fcc_cubic_coset(0, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fcc_cubic_coset(1, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fcc_cubic_coset(2, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fcc_cubic_coset(3, BCL_VOLUME_ARGS, r);
}
