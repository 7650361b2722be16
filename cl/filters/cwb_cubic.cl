/* Cosine-weighted tricubic B-spline (Csebfalvi, TVCG 2013): W F_a + (1 - W) F_b with F the
 * tricubic B-spline of each sub-lattice (tricubic.h) and W of cosine_weight.h: 16 fetches.
 * At lambda = 1 it interpolates once each sub-lattice is prefiltered with its own cubic
 * B-spline prefilter. */
float bcl_cwb_cubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_cosine_blend(bcl_cosine_weight(r), bcl_tricubic(BCL_VOLUME_ARGS, 0, r),
                            bcl_tricubic(BCL_VOLUME_ARGS, 1, r));
}
