/* Quintic BCC box spline from 16 linear fetches: its 32 lattice points (box_quintic.h) are
 * 8 pairs per sub-lattice one lattice edge apart, and two non-negative weights w0, w1 on an
 * edge are one linear fetch at t = w1 / (w0 + w1) weighted w0 + w1 (the seed's Eq. 18). No
 * four of the points have weights of the bilinear form (checked by the derivation), so no
 * fetch covers more than one edge. The guarded division gives t = 0 where both are 0. */
float bcl_box_quintic_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_quintic_frame f = bcl_quintic_frame_at(r);
    float w[BCL_QUINTIC_POINTS];
    bcl_quintic_weights(f, w);
    float sum = 0.0f;
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_a[m];
        int3 i = bcl_quintic_index(f, p.x);
        float wp = w[p.x] + w[p.y];
        sum += wp * bcl_edge_a(BCL_VOLUME_ARGS, i, bcl_quintic_edge(f, p.x, p.y),
                               bcl_div(w[p.y], wp));
    }
    #pragma unroll
    for (int m = 0; m < 8; ++m) {
        int2 p = bcl_quintic_pairs_b[m];
        int3 i = bcl_quintic_index(f, p.x);
        float wp = w[p.x] + w[p.y];
        sum += wp * bcl_edge_b(BCL_VOLUME_ARGS, i, bcl_quintic_edge(f, p.x, p.y),
                               bcl_div(w[p.y], wp));
    }
    return sum;
}
