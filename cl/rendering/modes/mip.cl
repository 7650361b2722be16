/* Mode mip: the maximum value along the ray (the entry point included), mapped through the
 * window view->window = (level - width / 2, 1 / width, use the transfer function, 0) to
 * grey with alpha 1, or through the transfer function to its RGBA, premultiplied; depth the
 * distance to the first sample that reaches the maximum. */

typedef struct {
    float max, t;    /* the maximum so far and where it was first reached */
} bcl_mip_state;

inline bool bcl_mip_init(bcl_mip_state *s, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->max = v0;
    s->t = ray->t0;
    return false;
}

inline bool bcl_mip_step(bcl_mip_state *s, const bcl_ray *ray, float tp, float vp, float t,
                         float v, BCL_RAY_PARAMS) {
    if (v > s->max) {
        s->max = v;
        s->t = t;
    }
    return false;
}

/* A block can only matter if it may hold a value above the maximum so far. */
inline bool bcl_mip_matters(const bcl_mip_state *s, float2 range, BCL_RAY_PARAMS) {
    return range.y > s->max;
}

/* A sample that cannot raise the maximum leaves its segment nothing. */
inline int bcl_mip_pairs(__constant bcl_view *view) { return 0; }

inline float4 bcl_mip_finish(const bcl_mip_state *s, const bcl_ray *ray, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->t;
    if (view->window.z != 0.0f) {
        float4 c = bcl_tf(tf, view, s->max);
        return (float4)(c.xyz * c.w, c.w);
    }
    float g = clamp((s->max - view->window.x) * view->window.y, 0.0f, 1.0f);
    return (float4)(g, g, g, 1.0f);
}
