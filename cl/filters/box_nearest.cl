/* Linear BCC box spline from 4 nearest-neighbour fetches (Finkbeiner et al. 2010): the four
 * tetrahedron vertices with their barycentric weights. */
float bcl_box_nearest_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    return (1.0f - t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r1)
         + (t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.r2)
         + (t.y - t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r3)
         + (t.y + t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, t.r4);
}
