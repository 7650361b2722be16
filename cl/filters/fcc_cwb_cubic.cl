/* Cosine-weighted FCC tricubic B-spline: sum_s W_s F_s with F_s the tricubic B-spline of coset
 * s (tricubic.h, 8 fetches) and W_s of fcc_cosine_weight.h: 32 fetches. At lambda = 1 it
 * interpolates once each coset is prefiltered with its own cubic B-spline prefilter. */
float bcl_fcc_cwb_cubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_fcc_cosine_blend(r, bcl_tricubic(BCL_VOLUME_ARGS, 0, r),
                                bcl_tricubic(BCL_VOLUME_ARGS, 1, r),
                                bcl_tricubic(BCL_VOLUME_ARGS, 2, r),
                                bcl_tricubic(BCL_VOLUME_ARGS, 3, r));
}

/* Derivatives up to `order`: the product rule over the weights and each coset's tricubic
 * derivatives (fcc_cosine_weight.h, tricubic.h), 128 fetches with the gradient, 368 with the
 * Hessian. */
inline void bcl_fcc_cwb_cubic_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    float f0[10], f1[10], f2[10], f3[10];
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, order, f0);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 1, r, order, f1);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 2, r, order, f2);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 3, r, order, f3);
    bcl_fcc_cosine_blend_derivatives(r, order, f0, f1, f2, f3, d);
}
void bcl_fcc_cwb_cubic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_cwb_cubic_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_fcc_cwb_cubic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_cwb_cubic_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
