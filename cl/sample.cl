/* Skeleton: evaluate BCL_FILTER at n world-space points (x, y, z), one work-item each. */
__kernel void bcl_sample(BCL_VOLUME_TYPE vol, int4 dims, float4 origin, float4 inv_spacing,
                         __global const float *restrict points, __global float *restrict out,
                         uint n
#ifdef BCL_COUNT_FETCHES
                         , __global int *restrict fetches
#endif
) {
    size_t g = get_global_id(0);
    if (g >= n) return;
    float3 r = (vload3(g, points) - origin.xyz) * inv_spacing.xyz;
    /* Far outside the volume the value no longer changes in a useful way; this bound keeps
     * integer conversions defined. */
    r = clamp(r, -1048576.0f, 1048576.0f);
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif
    out[g] = BCL_FILTER(BCL_VOLUME_ARGS, r);
#ifdef BCL_COUNT_FETCHES
    fetches[g] = count;
#endif
}
