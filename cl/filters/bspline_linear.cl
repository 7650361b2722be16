/* BCC trilinear B-spline: the mean of a trilinear fetch from each sub-lattice (each halved
 * before the sum, so two values within float32 never overflow to inf). */
float bcl_bspline_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.5f * bcl_fetch_a(BCL_VOLUME_ARGS, r) + 0.5f * bcl_fetch_b(BCL_VOLUME_ARGS, r);
}
