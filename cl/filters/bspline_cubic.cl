/* BCC tricubic B-spline: the mean of the tricubic B-spline of each sub-lattice (each halved
 * before the sum, so values within float32 never overflow to inf), each from
 * 8 trilinear fetches (tricubic.h, joined before this file: Filter.includes): 16 fetches.
 * Not interpolating, and no prefilter makes it so (the a = +1, b = -1 checkerboard gives 0). */
float bcl_bspline_cubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.5f * bcl_tricubic(BCL_VOLUME_ARGS, 0, r) + 0.5f * bcl_tricubic(BCL_VOLUME_ARGS, 1, r);
}

/* Derivatives up to `order`: the mean of each sub-lattice's (tricubic.h), 64 fetches with
 * the gradient, 184 with the Hessian. */
inline void bcl_bspline_cubic_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    float da[10], db[10];
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, order, da);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 1, r, order, db);
    bcl_derivatives_mean(BCL_DERIVATIVE_FLOATS(order), da, db, d);
}
void bcl_bspline_cubic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_bspline_cubic_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_bspline_cubic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_bspline_cubic_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
