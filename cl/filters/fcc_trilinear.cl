/* FCC trilinear B-spline: the mean of the four cosets' trilinear interpolants, one trilinear
 * fetch each (bcl_fetch_coset reads coset s at its own index r - offset): 4 fetches. Each
 * term is a quarter before the sum, so values within float32 never overflow to inf. Not
 * interpolating: a coset's sample is averaged with the other three cosets' interpolants. */
float bcl_fcc_trilinear_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.25f * bcl_fetch_coset(0, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(1, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(2, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(3, BCL_VOLUME_ARGS, r);
}

/* Value and gradient: the mean of the four cosets' exact trilinear gradients (sublattice.h),
 * 6 fetches each: 24. Piecewise trilinear: no Hessian. The mean of two pairs' means is the
 * quarter-weighted sum (halving is exact), with no overflow of finite values. */
void bcl_fcc_trilinear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    float d0[4], d1[4], d2[4], d3[4], m01[4], m23[4];
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 0, r, d0);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 1, r, d1);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 2, r, d2);
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 3, r, d3);
    bcl_derivatives_mean(4, d0, d1, m01);
    bcl_derivatives_mean(4, d2, d3, m23);
    bcl_derivatives_mean(4, m01, m23, d);
}
