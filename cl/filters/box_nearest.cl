/* Linear BCC box spline from 4 nearest-neighbour fetches (Finkbeiner et al. 2010):
 * the tetrahedron r1, r2 (from a) and r3, r4 (from b) around r, with the barycentric weights
 * 1-x-y, x-y, y-z, y+z of the paper's Section 4.3 (x >= y >= z the sorted |r - round(r)|). */
float box_nearest(BCL_VOLUME_PARAMS, float3 r) {
    float3 base = round(r);
    float3 d = r - base;
    float3 a = fabs(d);
    int3 ib = convert_int3(base);
    int3 s = select((int3)(1), (int3)(-1), d < 0.0f);

    /* A permutation even where components tie: max to the lowest axis, min to the highest. */
    int p1 = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    int p3 = (a.z <= a.y && a.z <= a.x) ? 2 : (a.y <= a.x ? 1 : 0);
    float x = fmax(a.x, fmax(a.y, a.z));
    float z = fmin(a.x, fmin(a.y, a.z));
    float y = bcl_median3(a.x, a.y, a.z);

    int3 r2 = ib + s * bcl_axis(p1);
    int3 r4 = ib + min(s, (int3)(0));         /* b-index of base + s/2 */
    int3 r3 = r4 - s * bcl_axis(p3);

    return (1.0f - x - y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, ib)
         + (x - y) * bcl_fetch_a_nearest(BCL_VOLUME_ARGS, r2)
         + (y - z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, r3)
         + (y + z) * bcl_fetch_b_nearest(BCL_VOLUME_ARGS, r4);
}
