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

/* Exact derivatives, where the program is built with BCL_DERIVATIVES=1 or 2 for a filter
 * that has them (bcl.FILTERS[n].derivatives >= that order): the filter's own
 * bcl_<name>_grad_index / bcl_<name>_hess_index (a-index units) write d[0] the value,
 * d[1..3] d/dx, d/dy, d/dz and (hess) d[4..9] h_xx, h_yy, h_zz, h_xy, h_xz, h_yz. Here they
 * are also given at world p, in world units: each derivative along axis i scaled by
 * inv_spacing_i (the chain rule through r = (p - origin) * inv_spacing). */
inline void bcl_derivatives_to_world(bcl_volume v, int order, float *d) {
    float sx = v.inv_spacing.x, sy = v.inv_spacing.y, sz = v.inv_spacing.z;
    d[1] *= sx;
    d[2] *= sy;
    d[3] *= sz;
    if (order >= 2) {
        d[4] *= sx * sx;
        d[5] *= sy * sy;
        d[6] *= sz * sz;
        d[7] *= sx * sy;
        d[8] *= sx * sz;
        d[9] *= sy * sz;
    }
}

/* bcl_filter_<kind>_index (a-index units), bcl_filter_<kind> and bcl_<name>_<kind> (world p,
 * world units; e.g. bcl_box_linear_grad) for kind grad (order 1) and hess (order 2). */
#define BCL_DERIVATIVE_FUNCTIONS(KIND, ORDER)                                                 \
    inline void bcl_filter_##KIND##_index(BCL_VOLUME_TYPE vol, bcl_volume v BCL_COUNTER_PARAM,  \
                                          float3 r, float *d) {                               \
        BCL_NAME3(bcl_, BCL_FILTER, _##KIND##_index)(vol, v.dims BCL_VOLUME_QUANT(v)           \
                                                    BCL_COUNTER_ARG, r, d);                   \
    }                                                                                         \
    inline void bcl_filter_##KIND(BCL_VOLUME_TYPE vol, bcl_volume v BCL_COUNTER_PARAM,          \
                                  float3 p, float *d) {                                       \
        bcl_filter_##KIND##_index(vol, v BCL_COUNTER_ARG, bcl_world_to_index(v, p), d);       \
        bcl_derivatives_to_world(v, ORDER, d);                                                \
    }                                                                                         \
    inline void BCL_NAME3(bcl_, BCL_FILTER, _##KIND)(BCL_VOLUME_TYPE vol,                      \
                                                    bcl_volume v BCL_COUNTER_PARAM, float3 p, \
                                                    float *d) {                               \
        bcl_filter_##KIND(vol, v BCL_COUNTER_ARG, p, d);                                      \
    }
#if defined(BCL_DERIVATIVES) && BCL_DERIVATIVES >= 1
BCL_DERIVATIVE_FUNCTIONS(grad, 1)
#endif
#if defined(BCL_DERIVATIVES) && BCL_DERIVATIVES >= 2
BCL_DERIVATIVE_FUNCTIONS(hess, 2)
#endif
#undef BCL_DERIVATIVE_FUNCTIONS
#endif
#endif
