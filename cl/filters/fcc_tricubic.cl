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

/* Derivatives up to `order`: the mean of the four cosets' (tricubic.h), as the mean of two
 * pairs' means (sublattice.h): 128 fetches with the gradient, 368 with the Hessian. */
inline void bcl_fcc_tricubic_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    float d0[10], d1[10], d2[10], d3[10], m01[10], m23[10];
    int n = BCL_DERIVATIVE_FLOATS(order);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, order, d0);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 1, r, order, d1);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 2, r, order, d2);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 3, r, order, d3);
    bcl_derivatives_mean(n, d0, d1, m01);
    bcl_derivatives_mean(n, d2, d3, m23);
    bcl_derivatives_mean(n, m01, m23, d);
}
void bcl_fcc_tricubic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_tricubic_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_fcc_tricubic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_tricubic_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
