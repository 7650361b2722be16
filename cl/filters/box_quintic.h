/* bcl: the quintic box spline's tables in the canonical frame (box_frame.h), shared by
 * box_quintic.cl and box_quintic_nearest.cl; joined after box_frame.h and
 * box_quintic_pieces.h (the tables it indexes): 32 lattice points with one polynomial each. */
#ifndef BCL_BOX_QUINTIC_H
#define BCL_BOX_QUINTIC_H

inline int3 bcl_quintic_index(bcl_box_frame f, int j) {
    return bcl_box_frame_index(f, bcl_quintic_q[j]);
}

/* The lattice edge from table point j0 to j1 (one unit step). */
inline int3 bcl_quintic_edge(bcl_box_frame f, int j0, int j1) {
    int3 i = bcl_quintic_index(f, j0), k = bcl_quintic_index(f, j1);
    return (int3)(k.x - i.x, k.y - i.y, k.z - i.z);
}

/* w[j] = M8(q_j - d), each point by its own piece (box_frame.h: BCL_BOX_WEIGHTS_OF). */
#define BCL_QUINTIC_WEIGHTS_OF(K, FIRST, END) \
    BCL_BOX_WEIGHTS_OF(bcl_quintic_q, bcl_m8, K, FIRST, END)

inline void bcl_quintic_weights(bcl_box_frame f, float *w) {
    BCL_QUINTIC_PIECES(BCL_QUINTIC_WEIGHTS_OF)
}

#define BCL_QUINTIC_DERIVATIVES_OF(K, FIRST, END) \
    BCL_BOX_DERIVATIVES_OF(bcl_quintic_q, bcl_m8, K, FIRST, END)

/* Value and derivatives up to `order` (api.h's layout, a-index units) of sum_j s[j] w_j at the
 * frame's point (box_frame.h: BCL_BOX_DERIVATIVES_OF, bcl_box_frame_derivatives). */
inline void bcl_quintic_derivatives(bcl_box_frame f, const float *s, int order, float *d) {
    float c[10] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    BCL_QUINTIC_PIECES(BCL_QUINTIC_DERIVATIVES_OF)
    bcl_box_frame_derivatives(f, c, order, d);
}
#endif
