/* Cosine-weighted FCC trilinear B-spline: sum_s W_s F_s with F_s the trilinear fetch of coset
 * s and W_s of fcc_cosine_weight.h: 4 fetches. At lambda = 1 it interpolates without a
 * prefilter. */
float bcl_fcc_cwb_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_fcc_cosine_blend(r, bcl_fetch_coset(0, BCL_VOLUME_ARGS, r),
                                bcl_fetch_coset(1, BCL_VOLUME_ARGS, r),
                                bcl_fetch_coset(2, BCL_VOLUME_ARGS, r),
                                bcl_fetch_coset(3, BCL_VOLUME_ARGS, r));
}

/* Value and gradient: the product rule over the weights and each coset's exact trilinear
 * gradient (fcc_cosine_weight.h, sublattice.h): 24 fetches. Piecewise trilinear: no Hessian. */
void bcl_fcc_cwb_linear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    float f0[4], f1[4], f2[4], f3[4];
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 0, r, f0);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 1, r, f1);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 2, r, f2);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 3, r, f3);
    bcl_fcc_cosine_blend_derivatives(r, 1, f0, f1, f2, f3, d);
}
