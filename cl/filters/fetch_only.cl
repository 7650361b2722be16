/* The benchmark's bound: the same number and kind of fetches as a filter (BCL_FETCH_ONLY_N
 * and BCL_FETCH_ONLY_NEAREST / _EDGE / _SINGLE) with trivial arithmetic. Like the filters'
 * fetches they stay within the cell of r and alternate a and b; edge and nearest fetches
 * step along an axis picked from r (as a filter's tetrahedron does), so they touch as many
 * cache lines as the filter's own, not just neighbours along x. Scalar, as every kernel
 * (common.h), and unrolled, so that the skeleton's loop over points stays innermost. */
#if defined(BCL_STORAGE_BUFFER) && defined(BCL_FETCH_ONLY_BUFFER_NEAREST)
/* On buffers a tricubic filter reads each coset's 4 x 4 x 4 nearest samples around r
 * (tricubic.h): BCL_FETCH_ONLY_BUFFER_NEAREST of them, coset by coset. */
float bcl_fetch_only_index(BCL_VOLUME_PARAMS, float3 r) {
    float sum = 0.0f;
    int ix = convert_int(bcl_floor(r.x)), iy = convert_int(bcl_floor(r.y)),
        iz = convert_int(bcl_floor(r.z));
#pragma unroll
    for (int k = 0; k < BCL_FETCH_ONLY_BUFFER_NEAREST; ++k) {
        int n = k % 64;
        sum += bcl_fetch_coset_nearest(k / 64, BCL_VOLUME_ARGS,
                                       (int3)(ix - 1 + n % 4, iy - 1 + n / 4 % 4, iz - 1 + n / 16));
    }
    return sum;
}
#else
float bcl_fetch_only_index(BCL_VOLUME_PARAMS, float3 r) {
    float sum = 0.0f;
    float fx = bcl_floor(r.x), fy = bcl_floor(r.y);
    int ix = convert_int(fx), iy = convert_int(fy), iz = convert_int(bcl_floor(r.z));
    float t = r.x - fx;
    int p = convert_int(3.0f * (r.y - fy)) % 3;
#pragma unroll
    for (int k = 0; k < BCL_FETCH_ONLY_N; ++k) {
        int3 step = bcl_axis((p + k) % 3);
#if defined(BCL_FETCH_ONLY_NEAREST)
        int h = k >> 1;
        int3 i = (int3)(ix + h * step.x, iy + h * step.y, iz + h * step.z);
        sum += (k & 1) ? bcl_fetch_b_nearest(BCL_VOLUME_ARGS, i)
                       : bcl_fetch_a_nearest(BCL_VOLUME_ARGS, i);
#elif defined(BCL_FETCH_ONLY_EDGE)
        int3 i = (int3)(ix, iy, iz);
        sum += (k & 1) ? bcl_edge_b(BCL_VOLUME_ARGS, i, step, t)
                       : bcl_edge_a(BCL_VOLUME_ARGS, i, step, t);
#else
        float3 q = (float3)(r.x + 0.25f * k, r.y + 0.25f * k, r.z + 0.25f * k);
#if defined(BCL_FETCH_ONLY_SINGLE)
        sum += bcl_fetch_a(BCL_VOLUME_ARGS, q);
#else
        sum += (k & 1) ? bcl_fetch_b(BCL_VOLUME_ARGS, q) : bcl_fetch_a(BCL_VOLUME_ARGS, q);
#endif
#endif
    }
    return sum;
}
#endif
