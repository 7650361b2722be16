/* The benchmark's bound: the same number and kind of fetches as a filter (BCL_FETCH_ONLY_N
 * and BCL_FETCH_ONLY_NEAREST / _EDGE / _SINGLE), at positions that cost nothing to compute. */
float fetch_only(BCL_VOLUME_PARAMS, float3 r) {
    float sum = 0.0f;
    int3 i = convert_int3(r);
    float t = r.x - floor(r.x);
    for (int k = 0; k < BCL_FETCH_ONLY_N; ++k) {
#if defined(BCL_FETCH_ONLY_NEAREST)
        sum += (k & 1) ? bcl_fetch_b_nearest(BCL_VOLUME_ARGS, i + k)
                       : bcl_fetch_a_nearest(BCL_VOLUME_ARGS, i + k);
#elif defined(BCL_FETCH_ONLY_EDGE)
        sum += (k & 1) ? bcl_edge_b(BCL_VOLUME_ARGS, i + k, bcl_axis(k % 3), t)
                       : bcl_edge_a(BCL_VOLUME_ARGS, i + k, bcl_axis(k % 3), t);
#elif defined(BCL_FETCH_ONLY_SINGLE)
        sum += bcl_fetch_a(BCL_VOLUME_ARGS, r + 0.25f * k);
#else
        sum += (k & 1) ? bcl_fetch_b(BCL_VOLUME_ARGS, r + 0.25f * k)
                       : bcl_fetch_a(BCL_VOLUME_ARGS, r + 0.25f * k);
#endif
    }
    return sum;
}
