/* Image storage: the volume is an image3d_t read through the texture path.
 *  BCL_LAYOUT_RG          two channels, x = a[k][j][i], y = b[k][j][i]; linear sampler
 *                         (RGBA with z, w unused on devices without two-channel images)
 *  BCL_LAYOUT_INTERLEAVED one channel, depth 2*nz: slice 2k = a[k], slice 2k+1 = b[k];
 *                         nearest sampler (the Finkbeiner et al. baseline)
 *  BCL_LAYOUT_CC          one channel, a plain cubic volume; linear sampler
 * Texel (i, j, k) has its centre at image coordinate (i + 1/2, j + 1/2, k + 1/2), so a at
 * a-index position r is read at r + 1/2 and b (b-index = r - 1/2) at r itself.
 * Texels are float, or half (BCL_PRECISION_HALF: read_imagef returns the value), or unorm16
 * (BCL_PRECISION_UNORM16: read_imagef returns u / 65535, filtered; BCL_DEQUANT maps it to the
 * value after the fetch, with the host's quant for images, scale * 65535). */
#define BCL_VOLUME_TYPE __read_only image3d_t
#define BCL_VOLUME_KERNEL_TYPE BCL_VOLUME_TYPE

#ifdef BCL_LAYOUT_INTERLEAVED
__constant sampler_t bcl_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                   CLK_FILTER_NEAREST;

/* Indices are clamped here: the image clamp would mix a and b slices at the z border. */
inline float bcl_nearest(BCL_VOLUME_PARAMS, int lattice, int3 i) {
    BCL_COUNT();
    i = clamp(i, (int3)(0), dims.xyz - 1);
    return BCL_DEQUANT(read_imagef(vol, bcl_sampler, (int4)(i.x, i.y, 2 * i.z + lattice, 0)).x);
}
inline float bcl_fetch_a_nearest(BCL_VOLUME_PARAMS, int3 i) { return bcl_nearest(BCL_VOLUME_ARGS, 0, i); }
inline float bcl_fetch_b_nearest(BCL_VOLUME_PARAMS, int3 i) { return bcl_nearest(BCL_VOLUME_ARGS, 1, i); }
#else
__constant sampler_t bcl_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                   CLK_FILTER_LINEAR;

inline float bcl_fetch_a(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return BCL_DEQUANT(read_imagef(vol, bcl_sampler, (float4)(r + 0.5f, 0.0f)).x);
}
inline float bcl_edge_a(BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    return bcl_fetch_a(BCL_VOLUME_ARGS, convert_float3(i) + t * convert_float3(step));
}
#ifdef BCL_LAYOUT_RG
inline float bcl_fetch_b(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return BCL_DEQUANT(read_imagef(vol, bcl_sampler, (float4)(r, 0.0f)).y);
}
inline float bcl_edge_b(BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    return bcl_fetch_b(BCL_VOLUME_ARGS, convert_float3(i) + t * convert_float3(step) + 0.5f);
}
#endif
#endif
