/* Tricubic B-spline of a CC volume from 8 trilinear fetches (tricubic.h): the best CC filter
 * to set beside the BCC ones at the same sample count (interpolating once prefiltered). */
float bcl_cc_tricubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_tricubic(BCL_VOLUME_ARGS, 0, r);
}

/* Value with gradient (32 fetches) or with gradient and Hessian (92), by the derivative
 * weights on linear fetches (tricubic.h: bcl_tricubic_derivatives). */
void bcl_cc_tricubic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, 1, d);
}
void bcl_cc_tricubic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, 2, d);
}
