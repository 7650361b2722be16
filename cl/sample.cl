/* Skeleton: evaluate BCL_FILTER (or its derivatives) at n world-space points (x, y, z). Each
 * work-item takes a run of consecutive points, as many as the host's global size leaves it
 * (n / global size, rounded up; one on GPUs, bcl.Device.points_per_item on CPUs), in a loop
 * that CPU compilers vectorize across points (common.h). Any global size is correct. A point
 * with a NaN or infinite coordinate sets *status to 1 (the host then refuses the call), so
 * the host need not scan the points itself. */
/* BCL_DERIVATIVES (0, 1 or 2): what each point's output holds, BCL_SAMPLE_WIDTH floats: the
 * value; or the value and gradient; or those and the Hessian (api.h's order, world units). */
#ifndef BCL_DERIVATIVES
#define BCL_DERIVATIVES 0
#endif
#if BCL_DERIVATIVES == 0
#define BCL_SAMPLE_WIDTH 1
#elif BCL_DERIVATIVES == 1
#define BCL_SAMPLE_WIDTH 4
#define BCL_SAMPLE_DERIVATIVES bcl_filter_grad
#else
#define BCL_SAMPLE_WIDTH 10
#define BCL_SAMPLE_DERIVATIVES bcl_filter_hess
#endif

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
    bcl_volume v = bcl_volume_make(dims, BCL_KERNEL_QUANT, origin, inv_spacing);   /* the device API: api.h */
    BCL_VECTORIZE
    for (size_t g = first; g < end; ++g) {
        float px = points[3 * g], py = points[3 * g + 1], pz = points[3 * g + 2];
        bad |= !((fabs(px) <= FLT_MAX) & (fabs(py) <= FLT_MAX) & (fabs(pz) <= FLT_MAX));
#ifdef BCL_COUNT_FETCHES
        int count = 0;
        int *bcl_nfetch = &count;
#endif
#if BCL_DERIVATIVES == 0
        out[g] = bcl_filter(vol, v BCL_COUNTER_ARG, (float3)(px, py, pz));
#else
        float d[BCL_SAMPLE_WIDTH];
        BCL_SAMPLE_DERIVATIVES(vol, v BCL_COUNTER_ARG, (float3)(px, py, pz), d);
        #pragma unroll
        for (int k = 0; k < BCL_SAMPLE_WIDTH; ++k)
            out[BCL_SAMPLE_WIDTH * g + k] = d[k];
#endif
#ifdef BCL_COUNT_FETCHES
        fetches[g] = count;
#endif
    }
    if (bad)
        atomic_or(status, 1);
}
