/* bcl: the canonical frame of the BCC box splines whose symmetries are the cube's 48
 * (box_quintic.h: M8; box_quartic7.cl: M7), joined before their generated pieces headers.
 * r is reduced to d = sorted |r - round(r)| (bcl_tetrahedron_at: 1/2 >= d.x >= d.y >= d.z
 * >= 0), where one fixed table of lattice points with one polynomial each gives the weights;
 * a point q of such a table (canonical frame) is the lattice point round(r) + q.x e1 + q.y e2
 * + q.z e3, e_c the signed real axis that canonical axis c came from. The filters unroll
 * their loops over the tables (#pragma unroll), so the tables fold into constants and the
 * weights stay in registers. In scalars, so the sampling loop vectorizes (cl/common.h): a
 * vector is only built from components and read by component. */
#ifndef BCL_BOX_FRAME_H
#define BCL_BOX_FRAME_H

typedef struct {
    int bx, by, bz;      /* round(r), an a point */
    int e1x, e1y, e1z;   /* real signed axes of the canonical x, y, z (+-1 or 0 each) */
    int e2x, e2y, e2z;
    int e3x, e3y, e3z;
    float dx, dy, dz;    /* r - base in the canonical frame */
} bcl_box_frame;

inline bcl_box_frame bcl_box_frame_at(float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    /* step_a = sign_p1 e_p1, step_b = -sign_p3 e_p3, the middle axis the one neither takes */
    bcl_box_frame f;
    f.bx = t.r1.x; f.by = t.r1.y; f.bz = t.r1.z;
    f.e1x = t.step_a.x; f.e1y = t.step_a.y; f.e1z = t.step_a.z;
    f.e2x = bcl_tetrahedron_middle(t.r1.x, t.r4.x, t.step_a.x, t.step_b.x);
    f.e2y = bcl_tetrahedron_middle(t.r1.y, t.r4.y, t.step_a.y, t.step_b.y);
    f.e2z = bcl_tetrahedron_middle(t.r1.z, t.r4.z, t.step_a.z, t.step_b.z);
    f.e3x = -t.step_b.x; f.e3y = -t.step_b.y; f.e3z = -t.step_b.z;
    f.dx = t.x; f.dy = t.y; f.dz = t.z;
    return f;
}

/* One component of table point q's index in its own sub-lattice: a points sit at integer
 * offsets, b points at half-integer ones, whose b index is the offset rounded down (b[i] is
 * at i + 1/2). */
inline int bcl_box_frame_offset(int base, int e1, int e2, int e3, float4 q) {
    return base + convert_int(bcl_floor(q.x * e1 + q.y * e2 + q.z * e3));
}

inline int3 bcl_box_frame_index(bcl_box_frame f, float4 q) {
    return (int3)(bcl_box_frame_offset(f.bx, f.e1x, f.e2x, f.e3x, q),
                  bcl_box_frame_offset(f.by, f.e1y, f.e2y, f.e3y, q),
                  bcl_box_frame_offset(f.bz, f.e1z, f.e2z, f.e3z, q));
}

/* w[j] = M(q_j - d) for d in the canonical region, for the points FIRST..END - 1 of TABLE
 * whose weight is piece K of the spline M (M##_K, origin M##_origin_K): at the sorted
 * |q_j - d| relative to the piece's origin. M >= 0; the max drops float32 rounding below 0
 * (pair ratios stay in [0, 1]). Unrolled, the table folds into constants and w stays in
 * registers (1.5x faster on PoCL). Needs f and w in scope. */
#define BCL_BOX_WEIGHTS_OF(TABLE, M, K, FIRST, END)                                        \
    _Pragma("unroll")                                                                      \
    for (int j = FIRST; j < END; ++j) {                                                   \
        float4 q = TABLE[j];                                                               \
        float ax = fabs(q.x - f.dx), ay = fabs(q.y - f.dy), az = fabs(q.z - f.dz);         \
        float3 u = (float3)(bcl_max(ax, bcl_max(ay, az)) - M##_origin_##K.x,              \
                            bcl_median3(ax, ay, az) - M##_origin_##K.y,                    \
                            bcl_min(ax, bcl_min(ay, az)) - M##_origin_##K.z);              \
        w[j] = bcl_max(M##_##K(u), 0.0f);                                                  \
    }

/* Derivatives from the samples s[j] (in table order) of the points, by the derivative
 * pieces (M##_K_x .. _yz, generated with the values). w_j = M(e) at e = sorted |q_j - d|:
 * with place(c) the slot of |q_c - d_c| in the sort (descending, ties by axis, as the
 * generators check) and sign_c that of q_c - d_c, d w / d d_c = -sign_c M_place(c) and
 * d2 w / d d_c d d_c' = sign_c sign_c' M_place(c)place(c') (M is C2, so ties and zero
 * components give the same value on either side). Accumulated in the canonical frame, c[0..9]
 * in api.h's layout; needs f, s, c and order in scope. */
inline float bcl_pick3(int p, float a, float b, float c) { return p == 0 ? a : (p == 1 ? b : c); }

/* The symmetric slot-Hessian's entry (p, q) from its 6 entries. */
inline float bcl_pick_hessian(int p, int q, float xx, float yy, float zz, float xy, float xz,
                              float yz) {
    return p == q ? bcl_pick3(p, xx, yy, zz) : bcl_pick3(p + q - 1, xy, xz, yz);
}

#define BCL_BOX_DERIVATIVES_OF(TABLE, M, K, FIRST, END)                                    \
    _Pragma("unroll")                                                                      \
    for (int j = FIRST; j < END; ++j) {                                                   \
        float4 q = TABLE[j];                                                               \
        float ex = q.x - f.dx, ey = q.y - f.dy, ez = q.z - f.dz;                           \
        float ax = fabs(ex), ay = fabs(ey), az = fabs(ez);                                 \
        int px = (ay > ax) + (az > ax), py = (ax >= ay) + (az > ay);                       \
        int pz = (ax >= az) + (ay >= az);                                                  \
        float3 u = (float3)(bcl_max(ax, bcl_max(ay, az)) - M##_origin_##K.x,              \
                            bcl_median3(ax, ay, az) - M##_origin_##K.y,                    \
                            bcl_min(ax, bcl_min(ay, az)) - M##_origin_##K.z);              \
        float sx = ex < 0.0f ? -s[j] : s[j], sy = ey < 0.0f ? -s[j] : s[j];               \
        float sz = ez < 0.0f ? -s[j] : s[j];                                               \
        float gx = M##_##K##_x(u), gy = M##_##K##_y(u), gz = M##_##K##_z(u);               \
        c[0] += s[j] * M##_##K(u);                                                         \
        c[1] -= sx * bcl_pick3(px, gx, gy, gz);                                            \
        c[2] -= sy * bcl_pick3(py, gx, gy, gz);                                            \
        c[3] -= sz * bcl_pick3(pz, gx, gy, gz);                                            \
        if (order >= 2) {                                                                  \
            float hxx = M##_##K##_xx(u), hyy = M##_##K##_yy(u);                            \
            float hzz = M##_##K##_zz(u), hxy = M##_##K##_xy(u);                            \
            float hxz = M##_##K##_xz(u), hyz = M##_##K##_yz(u);                            \
            float tx = ex < 0.0f ? -1.0f : 1.0f, ty = ey < 0.0f ? -1.0f : 1.0f;           \
            c[4] += s[j] * bcl_pick_hessian(px, px, hxx, hyy, hzz, hxy, hxz, hyz);         \
            c[5] += s[j] * bcl_pick_hessian(py, py, hxx, hyy, hzz, hxy, hxz, hyz);         \
            c[6] += s[j] * bcl_pick_hessian(pz, pz, hxx, hyy, hzz, hxy, hxz, hyz);         \
            c[7] += tx * sy * bcl_pick_hessian(px, py, hxx, hyy, hzz, hxy, hxz, hyz);      \
            c[8] += tx * sz * bcl_pick_hessian(px, pz, hxx, hyy, hzz, hxy, hxz, hyz);      \
            c[9] += ty * sz * bcl_pick_hessian(py, pz, hxx, hyy, hzz, hxy, hxz, hyz);      \
        }                                                                                  \
    }

/* The value and derivatives up to `order` (api.h's layout, a-index units) from c[0..9],
 * accumulated in the canonical frame: canonical d_c = e_c . (r - base), e_c a signed real
 * axis, so the real gradient is sum_c c_c e_c and the real Hessian E C E^T (E's columns the
 * e_c: a signed permutation). */
inline void bcl_box_frame_derivatives(bcl_box_frame f, const float *c, int order, float *d) {
    float e[3][3] = {{f.e1x, f.e2x, f.e3x}, {f.e1y, f.e2y, f.e3y}, {f.e1z, f.e2z, f.e3z}};
    float h[3][3] = {{c[4], c[7], c[8]}, {c[7], c[5], c[9]}, {c[8], c[9], c[6]}};
    d[0] = c[0];
    #pragma unroll
    for (int a = 0; a < 3; ++a)
        d[1 + a] = e[a][0] * c[1] + e[a][1] * c[2] + e[a][2] * c[3];
    if (order >= 2) {
        const int rows[6] = {0, 1, 2, 0, 0, 1}, cols[6] = {0, 1, 2, 1, 2, 2};
        #pragma unroll
        for (int k = 0; k < 6; ++k) {
            float sum = 0.0f;
            #pragma unroll
            for (int m = 0; m < 3; ++m)
                #pragma unroll
                for (int n = 0; n < 3; ++n)
                    sum += e[rows[k]][m] * h[m][n] * e[cols[k]][n];
            d[4 + k] = sum;
        }
    }
}
#endif
