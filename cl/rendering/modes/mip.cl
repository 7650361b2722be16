/* Mode mip: the maximum value along the ray (the entry point included), mapped through the
 * window (view->window_low = level - width / 2, view->window_scale = 1 / width) to grey
 * with alpha 1, or where view->window_tf through the transfer function to its RGBA,
 * premultiplied; depth the distance to the first sample that reaches the maximum. */

typedef struct {
    float max[BCL_RAYS], t[BCL_RAYS];    /* the maximum so far and where it was first reached */
} bcl_mip_state;

inline int bcl_mip_init(bcl_mip_state *s, int l, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->max[l] = v0;
    s->t[l] = ray->t0;
    return 0;
}

inline int bcl_mip_step(bcl_mip_state *s, int l, const bcl_ray *ray, float tp, float vp, float t,
                        float v, int live, BCL_RAY_PARAMS) {
    int more = live & (v > s->max[l]);
    s->max[l] = more ? v : s->max[l];
    s->t[l] = more ? t : s->t[l];
    return 0;
}

/* A block can only matter if it may hold a value above the maximum so far. */
inline int bcl_mip_matters(const bcl_mip_state *s, int l, float lo, float hi, BCL_RAY_PARAMS) {
    return hi > s->max[l];
}

/* A sample that cannot raise the maximum leaves its segment nothing. */
inline int bcl_mip_pairs(__constant bcl_view *view) { return 0; }

/* The block test reads the maximum so far: each ray tests its own block. */
inline int bcl_mip_skip_static(__constant bcl_view *view) { return 0; }

BCL_PIECE_WITHOUT_REFINEMENT(mip)

inline float4 bcl_mip_finish(const bcl_mip_state *s, int l, const bcl_ray *ray, float gx, float gy,
                             float gz, float nx, float ny, float nz, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->t[l];
    if (view->window_tf != 0) {
        float r, g, b, a;
        bcl_tf_at(tf, view, bcl_tf_index(view, s->max[l]), &r, &g, &b, &a);
        return (float4)(r * a, g * a, b * a, a);
    }
    float grey = clamp((s->max[l] - view->window_low) * view->window_scale, 0.0f, 1.0f);
    return (float4)(grey, grey, grey, 1.0f);
}
