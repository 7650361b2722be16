/* Skeleton: evaluate BCL_FILTER at n world-space points (x, y, z). Each work-item takes a
 * run of consecutive points, as many as the host's global size leaves it (n / global size,
 * rounded up; one on GPUs, bcl.Device.points_per_item on CPUs), in a loop that CPU
 * compilers vectorize across points (common.h). Any global size is correct. A point with a
 * NaN or infinite coordinate sets *status to 1 (the host then refuses the call), so the
 * host need not scan the points itself. */
#ifdef __clang__
#pragma clang attribute pop   /* pushed in common.h: the helpers are inlined, not the kernel */
#endif

__kernel void bcl_sample(BCL_VOLUME_KERNEL_PARAMS, float4 origin, float4 inv_spacing,
                         __global const float *restrict points, __global float *restrict out,
                         uint n, __global int *restrict status
#ifdef BCL_COUNT_FETCHES
                         , __global int *restrict fetches
#endif
) {
    size_t items = get_global_size(0);
    size_t per = (n + items - 1) / items;
    size_t first = get_global_id(0) * per;
    size_t end = min(first + per, (size_t)n);
    int bad = 0;
    BCL_VECTORIZE
    for (size_t g = first; g < end; ++g) {
        float px = points[3 * g], py = points[3 * g + 1], pz = points[3 * g + 2];
        bad |= !((fabs(px) <= FLT_MAX) & (fabs(py) <= FLT_MAX) & (fabs(pz) <= FLT_MAX));
        float x = bcl_clamp_position((px - origin.x) * inv_spacing.x);
        float y = bcl_clamp_position((py - origin.y) * inv_spacing.y);
        float z = bcl_clamp_position((pz - origin.z) * inv_spacing.z);
#ifdef BCL_COUNT_FETCHES
        int count = 0;
        int *bcl_nfetch = &count;
#endif
        out[g] = BCL_FILTER(BCL_VOLUME_ARGS, (float3)(x, y, z));
#ifdef BCL_COUNT_FETCHES
        fetches[g] = count;
#endif
    }
    if (bad)
        atomic_or(status, 1);
}
