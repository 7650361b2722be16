/* FCC tricubic B-spline: the mean of the four cosets' tricubic B-splines, each from 8
 * trilinear fetches at its own offset (tricubic.h's bcl_tricubic, joined before this file:
 * Filter.includes): 32 fetches. Each coset's term is a quarter before the sum (no overflow
 * to inf within float32). */
float bcl_fcc_tricubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.25f * bcl_tricubic(BCL_VOLUME_ARGS, 0, r)
         + 0.25f * bcl_tricubic(BCL_VOLUME_ARGS, 1, r)
         + 0.25f * bcl_tricubic(BCL_VOLUME_ARGS, 2, r)
         + 0.25f * bcl_tricubic(BCL_VOLUME_ARGS, 3, r);
}
