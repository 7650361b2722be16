/* Cosine-weighted trilinear B-spline (Csebfalvi, TVCG 2013): W F_a + (1 - W) F_b with F the
 * trilinear fetch of each sub-lattice and W of cosine_weight.h: 2 fetches. At lambda = 1 it
 * interpolates without a prefilter. */
float bcl_cwb_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_cosine_blend(bcl_cosine_weight(r), bcl_fetch_a(BCL_VOLUME_ARGS, r),
                            bcl_fetch_b(BCL_VOLUME_ARGS, r));
}

/* Value and gradient: the product rule over W and each sub-lattice's exact trilinear gradient
 * (cosine_weight.h, sublattice.h): 12 fetches. Piecewise trilinear: no Hessian. */
void bcl_cwb_linear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    float fa[4], fb[4];
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 0, r, fa);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 1, r, fb);
    bcl_cosine_blend_derivatives(r, 1, fa, fb, d);
}
