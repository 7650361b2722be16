/* BCC trilinear B-spline: the mean of a trilinear fetch from each sub-lattice (each halved
 * before the sum, so two values within float32 never overflow to inf). */
float bcl_bspline_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.5f * bcl_fetch_a(BCL_VOLUME_ARGS, r) + 0.5f * bcl_fetch_b(BCL_VOLUME_ARGS, r);
}

/* Value and gradient: the mean of each sub-lattice's exact trilinear gradient (sublattice.h),
 * 6 fetches each: 12. Piecewise trilinear: no Hessian. */
void bcl_bspline_linear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    float da[4], db[4];
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 0, r, da);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 1, r, db);
    bcl_derivatives_mean(4, da, db, d);
}
