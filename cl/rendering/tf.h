/* The transfer function, for modes dvr and mip. view->tf = (value lo, (K - 1) / (hi - lo),
 * K, 0): entry k of the K-entry table holds the RGBA at value lo + k (hi - lo) / (K - 1),
 * linear in between, clamped outside; colour straight (not premultiplied), opacity per
 * reference step (bcl/rendering/transfer.py). */

#ifdef BCL_TF_IMAGE
__constant sampler_t bcl_tf_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                      CLK_FILTER_LINEAR;
#endif

/* Where value v falls in the table, in [0, K - 1]. */
inline float bcl_tf_index(__constant bcl_view *view, float v) {
    return clamp((v - view->tf.x) * view->tf.y, 0.0f, view->tf.z - 1.0f);
}

/* The RGBA at table index x (bcl_tf_index). */
inline float4 bcl_tf_at(BCL_TF_TYPE tf, __constant bcl_view *view, float x) {
#ifdef BCL_TF_IMAGE
    return read_imagef(tf, bcl_tf_sampler, x + 0.5f);   /* texel k has its centre at k + 1/2 */
#else
    int i = min((int)x, (int)view->tf.z - 2);
    return mix(tf[i], tf[i + 1], x - (float)i);
#endif
}

inline float4 bcl_tf(BCL_TF_TYPE tf, __constant bcl_view *view, float v) {
    return bcl_tf_at(tf, view, bcl_tf_index(view, v));
}

/* True when table index x lies beyond the opaque entries (view->tf_opaque): zero opacity. */
inline bool bcl_tf_beyond(__constant bcl_view *view, float x) {
    return x <= view->tf_opaque.x || x >= view->tf_opaque.y;
}

/* The pre-integrated RGBA (premultiplied) of a full-step segment whose value runs from
 * table index xf to xb: bilinear in the P x P table of view->tf_pre = (P, (P - 1) / (K - 1)). */
inline float4 bcl_tf_segment(__global const float4 *restrict pre, __constant bcl_view *view,
                             float xf, float xb) {
    int p = (int)view->tf_pre.x;
    float2 q = (float2)(xf, xb) * view->tf_pre.y;
    int2 i = min(convert_int2(q), p - 2);
    float2 w = q - convert_float2(i);
    __global const float4 *row = pre + i.x * p + i.y;
    return mix(mix(row[0], row[1], w.y), mix(row[p], row[p + 1], w.y), w.x);
}

/* True when every value in range = (min, max) has zero opacity: the range lies beyond the
 * opaque entries (view->tf_opaque), or all the entries its values interpolate between are
 * transparent (tf_next: the first non-transparent entry). The same index as the lookup. */
inline bool bcl_tf_transparent(__global const int *restrict tf_next, __constant bcl_view *view,
                               float2 range) {
    float lo = bcl_tf_index(view, range.x), hi = bcl_tf_index(view, range.y);
    if (hi <= view->tf_opaque.x || lo >= view->tf_opaque.y) return true;
    return tf_next[(int)floor(lo)] > (int)ceil(hi);
}
