/* bcl: the canonical frame of the quintic box spline, shared by box_quintic.cl and
 * box_quintic_nearest.cl; joined after box_quintic_pieces.h (the table it indexes).
 * M8 has the 48 symmetries of the cube, so r is reduced to d = sorted |r - round(r)|
 * (bcl_tetrahedron_at: 1/2 >= d.x >= d.y >= d.z >= 0), where one fixed table of 32 lattice
 * points with one polynomial each gives the weights; a point q of that table (canonical
 * frame) is the lattice point round(r) + q.x e1 + q.y e2 + q.z e3, e_c the signed real axis
 * that canonical axis c came from. The filters unroll their loops over the tables
 * (#pragma unroll), so the tables fold into constants and the weights stay in registers. */
#ifndef BCL_BOX_QUINTIC_H
#define BCL_BOX_QUINTIC_H

typedef struct {
    int3 base;           /* round(r), an a point */
    float3 e1, e2, e3;   /* real signed axes of the canonical x, y, z */
    float3 d;            /* r - base in the canonical frame */
} bcl_quintic_frame;

inline bcl_quintic_frame bcl_quintic_frame_at(float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    /* signs of r - base: r4 = base + min(sign, 0); step_a = sign_p1 e_p1, step_b = -sign_p3 e_p3;
     * the middle axis is the one neither step takes */
    float3 s = convert_float3(1 + 2 * (t.r4 - t.r1));
    int3 middle = (int3)(1) - t.step_a * t.step_a - t.step_b * t.step_b;
    bcl_quintic_frame f;
    f.base = t.r1;
    f.e1 = convert_float3(t.step_a);
    f.e2 = s * convert_float3(middle);
    f.e3 = -convert_float3(t.step_b);
    f.d = (float3)(t.x, t.y, t.z);
    return f;
}

/* Index of table point j in its own sub-lattice: a points sit at integer offsets, b points
 * at half-integer ones, whose b index is the offset rounded down (b[i] is at i + 1/2). */
inline int3 bcl_quintic_index(bcl_quintic_frame f, int j) {
    float3 q = bcl_quintic_q[j].xyz;
    return f.base + convert_int3(floor(q.x * f.e1 + q.y * f.e2 + q.z * f.e3));
}
#endif
