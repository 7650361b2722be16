/* Quintic BCC box spline from 16 linear fetches: its 32 lattice points (box_quintic.h) are
 * 8 pairs per sub-lattice one lattice edge apart, and two non-negative weights w0, w1 on an
 * edge are one linear fetch at t = w1 / (w0 + w1) weighted w0 + w1 (the seed's Eq. 18). No
 * four of the points have weights of the bilinear form (checked by the derivation), so no
 * fetch covers more than one edge. The guarded division gives t = 0 where both are 0. */
float bcl_box_quintic_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_box_frame f = bcl_box_frame_at(r);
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

/* Derivatives: their weights change sign within an edge, so no pair is one linear fetch;
 * each point is read alone, as its edge's end (t = 0 or 1): 32 fetches, from which the value
 * and every derivative come (box_quintic.h: bcl_quintic_derivatives). */
inline void bcl_box_quintic_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    bcl_box_frame f = bcl_box_frame_at(r);
    float s[BCL_QUINTIC_POINTS];
#define BCL_QUINTIC_EDGE_ENDS(PAIRS, EDGE)                                   \
    _Pragma("unroll")                                                        \
    for (int m = 0; m < 8; ++m) {                                            \
        int2 p = PAIRS[m];                                                   \
        int3 i = bcl_quintic_index(f, p.x), e = bcl_quintic_edge(f, p.x, p.y); \
        s[p.x] = EDGE(BCL_VOLUME_ARGS, i, e, 0.0f);                          \
        s[p.y] = EDGE(BCL_VOLUME_ARGS, i, e, 1.0f);                          \
    }
    BCL_QUINTIC_EDGE_ENDS(bcl_quintic_pairs_a, bcl_edge_a)
    BCL_QUINTIC_EDGE_ENDS(bcl_quintic_pairs_b, bcl_edge_b)
#undef BCL_QUINTIC_EDGE_ENDS
    bcl_quintic_derivatives(f, s, order, d);
}
void bcl_box_quintic_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quintic_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
void bcl_box_quintic_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quintic_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
