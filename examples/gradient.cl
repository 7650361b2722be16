/* A user's own kernel over bcl's device API: the gradient magnitude of the reconstruction,
 * by central differences of the filter h apart (world units), on a grid of world points
 * corner + (i, j, k) spacing. Output [k][j][i] of size size.x x size.y x size.z. Build with
 * bcl.kernels.device_api(filter, storage).options; arguments: api.arguments(volume), then
 * the ones below. */
#include <bcl.h>

__kernel void gradient_magnitude(BCL_VOLUME_KERNEL_TYPE vol, int4 dims, float2 quant,
                                 float4 origin, float4 inv_spacing, float4 corner, float4 spacing,
                                 int4 size, float h, __global float *restrict out) {
    int i = get_global_id(0), j = get_global_id(1), k = get_global_id(2);
    bcl_volume v = bcl_volume_make(dims, quant, origin, inv_spacing);
    float x = corner.x + i * spacing.x, y = corner.y + j * spacing.y;
    float z = corner.z + k * spacing.z;
    float gx = bcl_filter(vol, v, (float3)(x + h, y, z)) - bcl_filter(vol, v, (float3)(x - h, y, z));
    float gy = bcl_filter(vol, v, (float3)(x, y + h, z)) - bcl_filter(vol, v, (float3)(x, y - h, z));
    float gz = bcl_filter(vol, v, (float3)(x, y, z + h)) - bcl_filter(vol, v, (float3)(x, y, z - h));
    out[(k * size.y + j) * size.x + i] = sqrt(gx * gx + gy * gy + gz * gz) / (2.0f * h);
}
