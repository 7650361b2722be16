/* Plain trilinear interpolation of a CC volume: the reference point, 1 linear fetch. */
float cc_trilinear(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_fetch_a(BCL_VOLUME_ARGS, r);
}
