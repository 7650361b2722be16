/* Linear BCC box spline from 4 nearest-neighbour fetches (Finkbeiner et al. 2010): the four
 * tetrahedron vertices with their barycentric weights. */
float bcl_box_nearest_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    return (1.0f - t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r1)
         + (t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r2)
         + (t.y - t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r3)
         + (t.y + t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r4);
}

/* Value and gradient (a-index units): the gradient is constant on each tetrahedron, from the
 * same 4 nearest samples (common.h: bcl_tetrahedron_gradient). Piecewise linear: no Hessian. */
void bcl_box_nearest_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    bcl_tetrahedron_gradient(t, bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r1),
                             bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r2),
                             bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r3),
                             bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r4), d);
}
