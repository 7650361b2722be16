/* The 6-direction cubic FCC box spline (Kim, Entezari & Peters 2008: the six nearest-
 * neighbour directions) from its piecewise polynomials (fcc_box6_pieces.h, derived exactly
 * by tools/derive_fcc6.py). r is reduced to the fundamental region of the FCC lattice:
 * d = r - p, p the nearest FCC point, sorted |d|: x >= y >= z >= 0, x + y <= 1/2, which the
 * knot plane x + y + z = 1/2 cuts into two cells, A and B, with a table of 16 points each
 * (the support's volume 4 times the density 4). Value: per coset one pair of points one cube
 * edge apart as one linear fetch (t = w1 / (w0 + w1), weighted w0 + w1; the guarded division
 * gives t = 0 where both are 0) and two single samples, 12 fetches: the fewest for cell B,
 * whose cosets' points are stars (one point and three neighbours); A would allow 9 (the
 * derivation's proof). Gradient and Hessian from the 16 samples. The canonical frame is
 * box_frame.h's (signed axes e1..e3, d), with the base twice the nearest FCC point. */

/* d = r - p for p the FCC point nearest r, in the canonical frame of sorted |d|, with
 * (bx, by, bz) = 2 p: 2 p is the nearest point of D3 (integers with an even sum) to 2 r,
 * each coordinate rounded, and if their sum is odd the farthest one rounded the other way
 * (Conway & Sloane). Ties (sort and rounding) are broken by axis, as bcl_tetrahedron_at's. */
inline bcl_box_frame bcl_fcc6_frame_at(float3 r) {
    float gx, gy, gz;
    float fx = bcl_round(2.0f * r.x, &gx), fy = bcl_round(2.0f * r.y, &gy);
    float fz = bcl_round(2.0f * r.z, &gz);
    int ix = convert_int(fx), iy = convert_int(fy), iz = convert_int(fz);
    float ax = fabs(gx), ay = fabs(gy), az = fabs(gz);
    int odd = (ix + iy + iz) & 1;
    int flip_x = odd & (ax >= ay) & (ax >= az), flip_y = odd & !flip_x & (ay >= az);
    int flip_z = odd & !flip_x & !flip_y;
    int ux = gx < 0.0f ? -1 : 1, uy = gy < 0.0f ? -1 : 1, uz = gz < 0.0f ? -1 : 1;
    ix += flip_x * ux; iy += flip_y * uy; iz += flip_z * uz;
    float dx = 0.5f * (gx - convert_float(flip_x * ux));
    float dy = 0.5f * (gy - convert_float(flip_y * uy));
    float dz = 0.5f * (gz - convert_float(flip_z * uz));
    ax = fabs(dx); ay = fabs(dy); az = fabs(dz);
    int sx = dx < 0.0f ? -1 : 1, sy = dy < 0.0f ? -1 : 1, sz = dz < 0.0f ? -1 : 1;
    int e1x = (ax >= ay) & (ax >= az), e1y = !e1x & (ay >= az), e1z = !e1x & !e1y;
    int e3z = (az <= ay) & (az <= ax), e3y = !e3z & (ay <= ax), e3x = !e3z & !e3y;
    bcl_box_frame f;
    f.bx = ix; f.by = iy; f.bz = iz;
    f.e1x = e1x * sx; f.e1y = e1y * sy; f.e1z = e1z * sz;
    f.e2x = (1 - e1x - e3x) * sx; f.e2y = (1 - e1y - e3y) * sy; f.e2z = (1 - e1z - e3z) * sz;
    f.e3x = e3x * sx; f.e3y = e3y * sy; f.e3z = e3z * sz;
    f.dx = bcl_max(ax, bcl_max(ay, az));
    f.dy = bcl_median3(ax, ay, az);
    f.dz = bcl_min(ax, bcl_min(ay, az));
    return f;
}

/* Twice the real position of table point j of the cell (b: B, else A), whose coordinates
 * are multiples of 1/2: its coset is 2 (x odd) + (y odd) (offsets (0, 1/2, 1/2),
 * (1/2, 0, 1/2), (1/2, 1/2, 0)), its index in that coset's own grid the halves rounded down.
 * In scalars, so the loop over points vectorizes (box_frame.h): the table's components are
 * selected one by one, and a vector is only built from components. */
typedef struct { int x, y, z; } bcl_fcc6_point;

inline bcl_fcc6_point bcl_fcc6_twice(bcl_box_frame f, int b, int j) {
    /* a blend, not a select: LLVM turns a select of two table loads into one load from a
     * selected address, a vector load the loop vectorizer refuses */
    int3 qa = convert_int3(2.0f * bcl_fcc6_q_a[j].xyz);
    int3 qb = convert_int3(2.0f * bcl_fcc6_q_b[j].xyz);
    int qx = qa.x + b * (qb.x - qa.x), qy = qa.y + b * (qb.y - qa.y);
    int qz = qa.z + b * (qb.z - qa.z);
    bcl_fcc6_point t;
    t.x = f.bx + qx * f.e1x + qy * f.e2x + qz * f.e3x;
    t.y = f.by + qx * f.e1y + qy * f.e2y + qz * f.e3y;
    t.z = f.bz + qx * f.e1z + qy * f.e2z + qz * f.e3z;
    return t;
}
inline int bcl_fcc6_coset(bcl_fcc6_point t) { return 2 * (t.x & 1) + (t.y & 1); }
inline int3 bcl_fcc6_index(bcl_fcc6_point t) { return (int3)(t.x >> 1, t.y >> 1, t.z >> 1); }

/* Sample j of the cell, read as a zero-length edge (the RGBA image layout has no nearest
 * fetch; t = 0 reads one texel on both storages). */
inline float bcl_fcc6_sample(BCL_VOLUME_PARAMS, bcl_box_frame f, int b, int j) {
    bcl_fcc6_point t = bcl_fcc6_twice(f, b, j);
    return bcl_edge_coset(bcl_fcc6_coset(t), BCL_VOLUME_ARGS, bcl_fcc6_index(t), (int3)(0),
                          0.0f);
}

#define BCL_FCC6_WEIGHTS_A(K, FIRST, END) BCL_BOX_WEIGHTS_OF(bcl_fcc6_q_a, bcl_fcc6, K, FIRST, END)
#define BCL_FCC6_WEIGHTS_B(K, FIRST, END) BCL_BOX_WEIGHTS_OF(bcl_fcc6_q_b, bcl_fcc6, K, FIRST, END)

float bcl_fcc_box6_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_box_frame f = bcl_fcc6_frame_at(r);
    int b = f.dx + f.dy + f.dz > 0.5f;
    float w[BCL_FCC6_POINTS], wb[BCL_FCC6_POINTS];   /* both cells' weights, then B's where b */
    BCL_FCC6_POINTS_A(BCL_FCC6_WEIGHTS_A)
    {
        float *w = wb;
        BCL_FCC6_POINTS_B(BCL_FCC6_WEIGHTS_B)
    }
    #pragma unroll
    for (int j = 0; j < 16; ++j)   /* BCL_FCC6_POINTS */
        w[j] = b ? wb[j] : w[j];
    float sum = 0.0f;
    #pragma unroll
    for (int c = 0; c < 4; ++c) {   /* per coset: the pair 4c, 4c + 1, then 4c + 2, 4c + 3 */
        int j = 4 * c;
        bcl_fcc6_point t0 = bcl_fcc6_twice(f, b, j), t1 = bcl_fcc6_twice(f, b, j + 1);
        int3 step = (int3)((t1.x - t0.x) >> 1, (t1.y - t0.y) >> 1, (t1.z - t0.z) >> 1);
        float wp = w[j] + w[j + 1];
        sum += wp * bcl_edge_coset(bcl_fcc6_coset(t0), BCL_VOLUME_ARGS, bcl_fcc6_index(t0), step,
                                   bcl_div(w[j + 1], wp));
        sum += w[j + 2] * bcl_fcc6_sample(BCL_VOLUME_ARGS, f, b, j + 2);
        sum += w[j + 3] * bcl_fcc6_sample(BCL_VOLUME_ARGS, f, b, j + 3);
    }
    return sum;
}

/* Built only where a program asks for derivatives (api.h's condition). Their weights change
 * sign within an edge, so each of the 16 points is read alone; the derivative pieces carried
 * back through the sort (box_frame.h). M6 is C1: its second derivatives are each cell's
 * own, and on a knot plane (x_i in Z/2, +-x +- y +- z in Z + 1/2) the Hessian is that of the
 * piece the ties select, one side's. */
#if defined(BCL_DERIVATIVES) && BCL_DERIVATIVES >= 1
#define BCL_FCC6_DERIVATIVES_A(K, FIRST, END) \
    BCL_BOX_DERIVATIVES_OF(bcl_fcc6_q_a, bcl_fcc6, K, FIRST, END)
#define BCL_FCC6_DERIVATIVES_B(K, FIRST, END) \
    BCL_BOX_DERIVATIVES_OF(bcl_fcc6_q_b, bcl_fcc6, K, FIRST, END)

inline void bcl_fcc_box6_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    bcl_box_frame f = bcl_fcc6_frame_at(r);
    int b = f.dx + f.dy + f.dz > 0.5f;
    float s[BCL_FCC6_POINTS];
    #pragma unroll
    for (int j = 0; j < 16; ++j)   /* BCL_FCC6_POINTS */
        s[j] = bcl_fcc6_sample(BCL_VOLUME_ARGS, f, b, j);
    float c[10] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    if (b) {
        BCL_FCC6_POINTS_B(BCL_FCC6_DERIVATIVES_B)
    } else {
        BCL_FCC6_POINTS_A(BCL_FCC6_DERIVATIVES_A)
    }
    bcl_box_frame_derivatives(f, c, order, d);
}
void bcl_fcc_box6_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_box6_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
#if BCL_DERIVATIVES >= 2
void bcl_fcc_box6_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_fcc_box6_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
#endif
#endif
