/* Linear BCC box spline from 4 nearest-neighbour fetches (Finkbeiner et al. 2010): the four
 * tetrahedron vertices with their barycentric weights. */
float box_nearest(BCL_VOLUME_PARAMS, float3 r) {
    bcl_tetrahedron t = bcl_tetrahedron_at(r);
    int3 r2 = t.base + t.sign * bcl_axis(t.p1);
    int3 r4 = t.base + min(t.sign, (int3)(0));
    int3 r3 = r4 - t.sign * bcl_axis(t.p3);
    return (1.0f - t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, t.base)
         + (t.x - t.y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, r2)
         + (t.y - t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, r3)
         + (t.y + t.z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, r4);
}
