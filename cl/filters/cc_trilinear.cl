/* Plain trilinear interpolation of a CC volume: the reference point, 1 linear fetch. */
float bcl_cc_trilinear_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_fetch_a(BCL_VOLUME_ARGS, r);
}

/* Value and gradient: the exact trilinear gradient from 6 fetches (sublattice.h). */
void bcl_cc_trilinear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_trilinear_gradient(BCL_VOLUME_ARGS, 0, r, d);
}
