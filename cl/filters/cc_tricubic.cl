/* Tricubic B-spline of a CC volume from 8 trilinear fetches (tricubic.h): the best CC filter
 * to set beside the BCC ones at the same sample count (interpolating once prefiltered). */
float bcl_cc_tricubic_index(BCL_VOLUME_PARAMS, float3 r) {
    return bcl_tricubic(BCL_VOLUME_ARGS, 0, r);
}
