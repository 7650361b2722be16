/* Plain trilinear interpolation of a CC volume: the reference point, 1 linear fetch. */
float bcl_cc_trilinear_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_fetch_a(BCL_VOLUME_ARGS, r);
}
