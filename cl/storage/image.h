/* Image storage: the volume is an image3d_t read through the texture path.
 *  BCL_LAYOUT_RG          two channels, x = a[k][j][i], y = b[k][j][i]; linear sampler
 *                         (RGBA with z, w unused on devices without two-channel images)
 *  BCL_LAYOUT_RGBA        four channels, channel s = coset s of an FCC volume; linear sampler
 *  BCL_LAYOUT_INTERLEAVED one channel, depth BCL_COSETS * nz: slice BCL_COSETS * k + s =
 *                         coset s's slice k; nearest sampler (the Finkbeiner et al. baseline)
 *  BCL_LAYOUT_CC          one channel, a plain cubic volume; linear sampler
 * Texel (i, j, k) has its centre at image coordinate (i + 1/2, j + 1/2, k + 1/2), so coset s
 * at a-index position r (its own index r - offset) is read at r + (1/2 - offset): a at
 * r + 1/2, BCC's b at r itself.
 * Texels are float, or half (BCL_PRECISION_HALF: read_imagef returns the value), or unorm16
 * (BCL_PRECISION_UNORM16: read_imagef returns u / 65535, filtered; BCL_DEQUANT maps it to the
 * value after the fetch, with the host's quant for images, scale * 65535). */
#define BCL_VOLUME_TYPE __read_only image3d_t
#define BCL_VOLUME_KERNEL_TYPE BCL_VOLUME_TYPE

#ifdef BCL_COSETS
#ifdef BCL_LAYOUT_INTERLEAVED
__constant sampler_t bcl_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                   CLK_FILTER_NEAREST;

/* Indices are clamped here: the image clamp would mix two cosets' slices at the z border. */
inline float bcl_fetch_coset_nearest(int s, BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    i = clamp(i, (int3)(0), dims.xyz - 1);
    return BCL_DEQUANT(read_imagef(vol, bcl_sampler,
                                   (int4)(i.x, i.y, BCL_COSETS * i.z + s, 0)).x);
}
#else
__constant sampler_t bcl_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                   CLK_FILTER_LINEAR;

/* Channel s of a texel: coset s (a CC image's one coset is channel x). */
inline float bcl_channel(float4 texel, int s) {
    return s == 0 ? texel.x : s == 1 ? texel.y : s == 2 ? texel.z : texel.w;
}
inline float bcl_fetch_coset(int s, BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    float4 at = (float4)(r.x + (0.5f - bcl_coset_x(s)), r.y + (0.5f - bcl_coset_y(s)),
                         r.z + (0.5f - bcl_coset_z(s)), 0.0f);
    return BCL_DEQUANT(bcl_channel(read_imagef(vol, bcl_sampler, at), s));
}
inline float bcl_edge_coset(int s, BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    float x = convert_float(i.x) + t * convert_float(step.x) + bcl_coset_x(s);
    float y = convert_float(i.y) + t * convert_float(step.y) + bcl_coset_y(s);
    float z = convert_float(i.z) + t * convert_float(step.z) + bcl_coset_z(s);
    return bcl_fetch_coset(s, BCL_VOLUME_ARGS, (float3)(x, y, z));
}
#endif
#endif
