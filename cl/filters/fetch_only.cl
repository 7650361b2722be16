/* The benchmark's bound: the same number and kind of fetches as a filter (BCL_FETCH_ONLY_N
 * and BCL_FETCH_ONLY_NEAREST / _EDGE / _SINGLE) with trivial arithmetic. Like the filters'
 * fetches they stay within the cell of r and alternate a and b; edge and nearest fetches
 * step along an axis picked from r (as a filter's tetrahedron does), so they touch as many
 * cache lines as the filter's own, not just neighbours along x. */
float fetch_only(BCL_VOLUME_PARAMS, float3 r) {
    float sum = 0.0f;
    float3 f = floor(r);
    int3 i = convert_int3(f);
    float t = r.x - f.x;
    int p = convert_int(3.0f * (r.y - f.y)) % 3;
    for (int k = 0; k < BCL_FETCH_ONLY_N; ++k) {
        int3 step = bcl_axis((p + k) % 3);
#if defined(BCL_FETCH_ONLY_NEAREST)
        sum += (k & 1) ? bcl_fetch_b_nearest(BCL_VOLUME_ARGS, i + (k >> 1) * step)
                       : bcl_fetch_a_nearest(BCL_VOLUME_ARGS, i + (k >> 1) * step);
#elif defined(BCL_FETCH_ONLY_EDGE)
        sum += (k & 1) ? bcl_edge_b(BCL_VOLUME_ARGS, i, step, t)
                       : bcl_edge_a(BCL_VOLUME_ARGS, i, step, t);
#elif defined(BCL_FETCH_ONLY_SINGLE)
        sum += bcl_fetch_a(BCL_VOLUME_ARGS, r + 0.25f * k);
#else
        sum += (k & 1) ? bcl_fetch_b(BCL_VOLUME_ARGS, r + 0.25f * k)
                       : bcl_fetch_a(BCL_VOLUME_ARGS, r + 0.25f * k);
#endif
    }
    return sum;
}
