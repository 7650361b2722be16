/* bcl: the device API over the program's one filter (BCL_FILTER=<name>, the function
 * bcl_<name>_index of cl/filters/<name>.cl), joined after it in bcl's own programs and
 * included last by bcl.h in a user's (docs/kernel-api.md). A volume is its memory object
 * (BCL_VOLUME_TYPE: an image3d_t or a buffer) and a bcl_volume: its sizes, sample scaling
 * and placement, the kernel arguments dims, quant, origin, inv_spacing in that order. */
#ifndef BCL_API_H
#define BCL_API_H

/* The volume's sizes (nx, ny, nz, 0), its samples' (offset, scale) (unorm16 samples u
 * stand for offset + scale u; other precisions ignore it) and placement: world p lies at
 * a-index (p - origin) * inv_spacing. */
typedef struct {
    int4 dims;
    float2 quant;
    float4 origin;
    float4 inv_spacing;
} bcl_volume;

inline bcl_volume bcl_volume_make(int4 dims, float2 quant, float4 origin, float4 inv_spacing) {
    bcl_volume v;
    v.dims = dims;
    v.quant = quant;
    v.origin = origin;
    v.inv_spacing = inv_spacing;
    return v;
}

/* For bcl's skeletons (BCL_VOLUME_KERNEL_PARAMS): their quant, or the identity. */
#ifdef BCL_PRECISION_UNORM16
#define BCL_KERNEL_QUANT quant
#define BCL_VOLUME_QUANT(v) , (v).quant
#else
#define BCL_KERNEL_QUANT ((float2)(0.0f, 1.0f))
#define BCL_VOLUME_QUANT(v)
#endif

/* World p to a-index units, bounded (bcl_clamp_position), in scalars. */
inline float3 bcl_world_to_index(bcl_volume v, float3 p) {
    return (float3)(bcl_clamp_position((p.x - v.origin.x) * v.inv_spacing.x),
                    bcl_clamp_position((p.y - v.origin.y) * v.inv_spacing.y),
                    bcl_clamp_position((p.z - v.origin.z) * v.inv_spacing.z));
}

#ifdef BCL_FILTER
#define BCL_PASTE3(a, b, c) a##b##c
#define BCL_NAME3(a, b, c) BCL_PASTE3(a, b, c)
/* bcl_<name>_index(BCL_VOLUME_PARAMS, r): the filter at r in a-index units (its own function) */
#define BCL_FILTER_INDEX BCL_NAME3(bcl_, BCL_FILTER, _index)

/* The program's filter under names that do not depend on which it is. */
inline float bcl_filter_index(BCL_VOLUME_TYPE vol, bcl_volume v BCL_COUNTER_PARAM, float3 r) {
    return BCL_FILTER_INDEX(vol, v.dims BCL_VOLUME_QUANT(v) BCL_COUNTER_ARG, r);
}
inline float bcl_filter(BCL_VOLUME_TYPE vol, bcl_volume v BCL_COUNTER_PARAM, float3 p) {
    return BCL_FILTER_INDEX(vol, v.dims BCL_VOLUME_QUANT(v) BCL_COUNTER_ARG, bcl_world_to_index(v, p));
}
/* bcl_<name>(vol, v, p): the filter at world p, e.g. bcl_box_linear */
inline float BCL_NAME3(bcl_, BCL_FILTER, )(BCL_VOLUME_TYPE vol, bcl_volume v BCL_COUNTER_PARAM,
                                           float3 p) {
    return bcl_filter(vol, v BCL_COUNTER_ARG, p);
}
#endif
#endif
