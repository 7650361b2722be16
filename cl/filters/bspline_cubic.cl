/* BCC tricubic B-spline: the mean of the tricubic B-spline of each sub-lattice (each halved
 * before the sum, so values within float32 never overflow to inf), each from
 * 8 trilinear fetches (tricubic.h, joined before this file: Filter.includes): 16 fetches.
 * Not interpolating, and no prefilter makes it so (the a = +1, b = -1 checkerboard gives 0). */
float bcl_bspline_cubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.5f * bcl_tricubic(BCL_VOLUME_ARGS, 0, r) + 0.5f * bcl_tricubic(BCL_VOLUME_ARGS, 1, r);
}
