/* Linear BCC box spline from 2 linear fetches (Domonkos & Csebfalvi, Eq. 19): one on the
 * a-edge r1-r2 at tA = (x-y)/(1-2y), one on the b-edge r4-r3 at (y-z)/(2y) (the paper's
 * -tB), blended by 2y. The divisions are guarded: where a denominator is 0 so is its
 * numerator, and the limit (a fetch at the edge's start) is used. */
float bcl_box_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    float two_y = 2.0f * t.y;
    float fA = bcl_edge_a(BCL_VOLUME_ARGS, t.r1, t.step_a, bcl_div(t.x - t.y, 1.0f - two_y));
    float fB = bcl_edge_b(BCL_VOLUME_ARGS, t.r4, t.step_b, bcl_div(t.y - t.z, two_y));
    return mix(fA, fB, two_y);
}

/* Value and gradient (a-index units): constant on each tetrahedron, from its 4 vertex samples,
 * read as the two edges' ends (t = 0 and 1: 4 fetches; common.h: bcl_tetrahedron_gradient).
 * Piecewise linear: no Hessian. */
void bcl_box_linear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    bcl_tetrahedron_gradient(t, bcl_edge_a(BCL_VOLUME_ARGS, t.r1, t.step_a, 0.0f),
                             bcl_edge_a(BCL_VOLUME_ARGS, t.r1, t.step_a, 1.0f),
                             bcl_edge_b(BCL_VOLUME_ARGS, t.r4, t.step_b, 1.0f),
                             bcl_edge_b(BCL_VOLUME_ARGS, t.r4, t.step_b, 0.0f), d);
}
