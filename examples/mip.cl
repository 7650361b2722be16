/* A user's own kernel over bcl's device API: a maximum intensity projection along the
 * user's own rays. Pixel (i, j) of a width x height image casts a ray from
 * corner + (i step.x, j step.y, 0) along +z, sampling the filter at `samples` points
 * step.z apart (world units), and keeps the largest value. Build with
 * bcl.kernels.device_api(filter, storage).options; arguments: api.arguments(volume), then
 * the ones below. */
#include <bcl.h>

__kernel void mip(BCL_VOLUME_KERNEL_TYPE vol, int4 dims, float2 quant, float4 origin,
                  float4 inv_spacing, float4 corner, float4 step, int width, int samples,
                  __global float *restrict image) {
    int i = get_global_id(0), j = get_global_id(1);
    bcl_volume v = bcl_volume_make(dims, quant, origin, inv_spacing);
    float x = corner.x + i * step.x, y = corner.y + j * step.y;
    float best = -INFINITY;
    for (int s = 0; s < samples; ++s)
        best = fmax(best, bcl_filter(vol, v, (float3)(x, y, corner.z + s * step.z)));
    image[j * width + i] = best;
}
