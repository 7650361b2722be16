/* Cosine-weighted tricubic B-spline (Csebfalvi, TVCG 2013): W F_a + (1 - W) F_b with F the
 * tricubic B-spline of each sub-lattice (tricubic.h) and W of cosine_weight.h: 16 fetches.
 * At lambda = 1 it interpolates once each sub-lattice is prefiltered with its own cubic
 * B-spline prefilter. */
float bcl_cwb_cubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_cosine_blend(bcl_cosine_weight(r), bcl_tricubic(BCL_VOLUME_ARGS, 0, r),
                            bcl_tricubic(BCL_VOLUME_ARGS, 1, r));
}

/* Derivatives up to `order`: the product rule over W and each sub-lattice's tricubic
 * derivatives (cosine_weight.h, tricubic.h), 64 fetches with the gradient, 184 with the
 * Hessian. */
inline void bcl_cwb_cubic_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    float fa[10], fb[10];
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 0, r, order, fa);
    bcl_tricubic_derivatives(BCL_VOLUME_ARGS, 1, r, order, fb);
    bcl_cosine_blend_derivatives(r, order, fa, fb, d);
}
void bcl_cwb_cubic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_cwb_cubic_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_cwb_cubic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_cwb_cubic_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
