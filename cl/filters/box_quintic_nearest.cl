/* Quintic BCC box spline (Entezari, Van De Ville & Moller 2008) from its piecewise
 * polynomials (box_quintic_pieces.h, derived exactly by tools/derive_box_quintic.py), one
 * nearest fetch per lattice point its support reaches: 32 (16 a, 16 b). The baseline. */
float bcl_box_quintic_nearest_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_box_frame f = bcl_box_frame_at(r);
    float w[BCL_QUINTIC_POINTS];
    bcl_quintic_weights(f, w);
    float sum = 0.0f;
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_a[m];
        sum += w[p.x] * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.x))
             + w[p.y] * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.y));
    }
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_b[m];
        sum += w[p.x] * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.x))
             + w[p.y] * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.y));
    }
    return sum;
}

/* Derivatives from the same 32 nearest fetches (box_quintic.h: bcl_quintic_derivatives). */
inline void bcl_box_quintic_nearest_derivatives(BCL_VOLUME_PARAMS, float3 r, int order,
                                                float *d) {
    bcl_box_frame f = bcl_box_frame_at(r);
    float s[BCL_QUINTIC_POINTS];
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_a[m];
        s[p.x] = bcl_fetch_a_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.x));
        s[p.y] = bcl_fetch_a_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.y));
    }
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_b[m];
        s[p.x] = bcl_fetch_b_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.x));
        s[p.y] = bcl_fetch_b_nearest(BCL_VOLUME_ARGS, bcl_quintic_index(f, p.y));
    }
    bcl_quintic_derivatives(f, s, order, d);
}
void bcl_box_quintic_nearest_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quintic_nearest_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_box_quintic_nearest_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quintic_nearest_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
