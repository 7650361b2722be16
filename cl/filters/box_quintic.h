/* bcl: the canonical frame of the quintic box spline, shared by box_quintic.cl and
 * box_quintic_nearest.cl; joined after box_quintic_pieces.h (the tables it indexes).
 * M8 has the 48 symmetries of the cube, so r is reduced to d = sorted |r - round(r)|
 * (bcl_tetrahedron_at: 1/2 >= d.x >= d.y >= d.z >= 0), where one fixed table of 32 lattice
 * points with one polynomial each gives the weights; a point q of that table (canonical
 * frame) is the lattice point round(r) + q.x e1 + q.y e2 + q.z e3, e_c the signed real axis
 * that canonical axis c came from. The filters unroll their loops over the tables
 * (#pragma unroll), so the tables fold into constants and the weights stay in registers.
 * In scalars, so the sampling loop vectorizes (cl/common.h): a vector is only built from
 * components and read by component. */
#ifndef BCL_BOX_QUINTIC_H
#define BCL_BOX_QUINTIC_H

typedef struct {
    int bx, by, bz;      /* round(r), an a point */
    int e1x, e1y, e1z;   /* real signed axes of the canonical x, y, z (+-1 or 0 each) */
    int e2x, e2y, e2z;
    int e3x, e3y, e3z;
    float dx, dy, dz;    /* r - base in the canonical frame */
} bcl_quintic_frame;

inline bcl_quintic_frame bcl_quintic_frame_at(float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    /* step_a = sign_p1 e_p1, step_b = -sign_p3 e_p3, the middle axis the one neither takes */
    bcl_quintic_frame f;
    f.bx = t.r1.x; f.by = t.r1.y; f.bz = t.r1.z;
    f.e1x = t.step_a.x; f.e1y = t.step_a.y; f.e1z = t.step_a.z;
    f.e2x = bcl_tetrahedron_middle(t.r1.x, t.r4.x, t.step_a.x, t.step_b.x);
    f.e2y = bcl_tetrahedron_middle(t.r1.y, t.r4.y, t.step_a.y, t.step_b.y);
    f.e2z = bcl_tetrahedron_middle(t.r1.z, t.r4.z, t.step_a.z, t.step_b.z);
    f.e3x = -t.step_b.x; f.e3y = -t.step_b.y; f.e3z = -t.step_b.z;
    f.dx = t.x; f.dy = t.y; f.dz = t.z;
    return f;
}

/* One component of table point j's index in its own sub-lattice: a points sit at integer
 * offsets, b points at half-integer ones, whose b index is the offset rounded down (b[i] is
 * at i + 1/2). */
inline int bcl_quintic_offset(int base, int e1, int e2, int e3, int j) {
    float4 q = bcl_quintic_q[j];
    return base + convert_int(bcl_floor(q.x * e1 + q.y * e2 + q.z * e3));
}

inline int3 bcl_quintic_index(bcl_quintic_frame f, int j) {
    return (int3)(bcl_quintic_offset(f.bx, f.e1x, f.e2x, f.e3x, j),
                  bcl_quintic_offset(f.by, f.e1y, f.e2y, f.e3y, j),
                  bcl_quintic_offset(f.bz, f.e1z, f.e2z, f.e3z, j));
}

/* The lattice edge from table point j0 to j1 (one unit step). */
inline int3 bcl_quintic_edge(bcl_quintic_frame f, int j0, int j1) {
    int3 i = bcl_quintic_index(f, j0), k = bcl_quintic_index(f, j1);
    return (int3)(k.x - i.x, k.y - i.y, k.z - i.z);
}

/* w[j] = M8(q_j - d) for d in the canonical region: each point's own piece, at the sorted
 * |q_j - d| relative to the piece's origin. M8 >= 0; the max drops float32 rounding below 0
 * so that pair ratios stay in [0, 1]. Unrolled, the table folds into constants and w stays
 * in registers (1.5x faster on PoCL). */
#define BCL_QUINTIC_WEIGHTS_OF(K, FIRST, END)                                              \
    _Pragma("unroll")                                                                      \
    for (int j = FIRST; j < END; ++j) {                                                   \
        float4 q = bcl_quintic_q[j];                                                       \
        float ax = fabs(q.x - f.dx), ay = fabs(q.y - f.dy), az = fabs(q.z - f.dz);         \
        float3 u = (float3)(bcl_max(ax, bcl_max(ay, az)) - bcl_m8_origin_##K.x,           \
                            bcl_median3(ax, ay, az) - bcl_m8_origin_##K.y,                 \
                            bcl_min(ax, bcl_min(ay, az)) - bcl_m8_origin_##K.z);           \
        w[j] = bcl_max(bcl_m8_##K(u), 0.0f);                                               \
    }

inline void bcl_quintic_weights(bcl_quintic_frame f, float *w) {
    BCL_QUINTIC_PIECES(BCL_QUINTIC_WEIGHTS_OF)
}
#endif
