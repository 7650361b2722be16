/* The transfer function, for modes dvr and mip: view->tf_low (lo), view->tf_scale
 * ((K - 1) / (hi - lo)), view->tf_entries (K): entry k of the K-entry table holds the RGBA at value lo + k (hi - lo) / (K - 1),
 * linear in between, clamped outside; colour straight (not premultiplied), opacity per
 * reference step (bcl/rendering/transfer.py). In scalars (rendering/ray.h). */

#ifdef BCL_TF_IMAGE
__constant sampler_t bcl_tf_sampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE |
                                      CLK_FILTER_LINEAR;
#endif

/* Where value v falls in the table, in [0, K - 1]. */
inline float bcl_tf_index(__constant bcl_view *view, float v) {
    return clamp((v - view->tf_low) * view->tf_scale, 0.0f, view->tf_entries - 1.0f);
}

/* The RGBA at table index x (bcl_tf_index), as *r, *g, *b, *a. */
inline void bcl_tf_at(BCL_TF_TYPE tf, __constant bcl_view *view, float x, float *r, float *g,
                      float *b, float *a) {
#ifdef BCL_TF_IMAGE
    float4 c = read_imagef(tf, bcl_tf_sampler, x + 0.5f);   /* texel k: centre at k + 1/2 */
    *r = c.x; *g = c.y; *b = c.z; *a = c.w;
#else
    int i = min((int)x, (int)view->tf_entries - 2);
    float w = x - (float)i;
    __global const float *e = tf + 4 * i;
    *r = e[0] + w * (e[4] - e[0]);
    *g = e[1] + w * (e[5] - e[1]);
    *b = e[2] + w * (e[6] - e[2]);
    *a = e[3] + w * (e[7] - e[3]);
#endif
}

/* True when table index x lies beyond the opaque entries (view->tf_clear_below, _above): zero opacity. */
inline int bcl_tf_beyond(__constant bcl_view *view, float x) {
    return (x <= view->tf_clear_below) | (x >= view->tf_clear_above);
}

/* Component k between rows e (front) and f (front + 1) of the pre-integrated table, weight
 * wf between them and wb between each row's entries back and back + 1. */
inline float bcl_tf_bilinear(__global const float *e, __global const float *f, int k,
                             float wf, float wb) {
    float near = e[k] + wb * (e[k + 4] - e[k]), far = f[k] + wb * (f[k + 4] - f[k]);
    return near + wf * (far - near);
}

/* The pre-integrated RGBA (premultiplied) of a full-step segment whose value runs from
 * table index xf to xb: bilinear in the P x P table (view->pre_entries = P, view->pre_scale = (P - 1) / (K - 1)). */
inline void bcl_tf_segment(__global const float *pre, __constant bcl_view *view,
                           float xf, float xb, float *r, float *g, float *b, float *a) {
    int p = view->pre_entries;
    float qf = xf * view->pre_scale, qb = xb * view->pre_scale;
    int i = min((int)qf, p - 2), j = min((int)qb, p - 2);
    float wf = qf - (float)i, wb = qb - (float)j;
    __global const float *e = pre + 4 * (i * p + j), *f = e + 4 * p;
    *r = bcl_tf_bilinear(e, f, 0, wf, wb);
    *g = bcl_tf_bilinear(e, f, 1, wf, wb);
    *b = bcl_tf_bilinear(e, f, 2, wf, wb);
    *a = bcl_tf_bilinear(e, f, 3, wf, wb);
}

/* True when every value in [lo, hi] has zero opacity: the range lies beyond the opaque
 * entries (view->tf_clear_below, _above), or all the entries its values interpolate between are
 * transparent (tf_next: the first non-transparent entry). The same index as the lookup. */
inline int bcl_tf_transparent(__global const int *tf_next, __constant bcl_view *view,
                              float lo, float hi) {
    float xl = bcl_tf_index(view, lo), xh = bcl_tf_index(view, hi);
    if (xh <= view->tf_clear_below || xl >= view->tf_clear_above) return 1;
#ifdef BCL_PREINTEGRATED
    /* the P x P table is read between its grid points (every (K - 1) / (P - 1) entries):
     * the entries a lookup in [xl, xh] meets span whole grid cells around it */
    float s = view->pre_scale, last = view->tf_entries - 1.0f;
    xl = floor(xl * s) / s;
    xh = fmin((floor(xh * s) + 1.0f) / s, last);
#endif
    return tf_next[(int)floor(xl)] > (int)ceil(xh);
}
