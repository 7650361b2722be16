/* Mode dvr: front-to-back emission-absorption compositing through the transfer function.
 * Sample k stands for the segment from the previous sample to it; its opacity is corrected
 * for the segment's length, alpha' = 1 - (1 - alpha)^(length / reference step), with
 * view->composite = (1 / reference step, termination opacity, shade, step / reference
 * step). Pre-integrated (view->tf_pre.z), the segment's RGBA comes from the table of
 * segments running from the value before to this one (Engel et al. 2001). The colour,
 * optionally Blinn-Phong shaded with the filter's gradient, comes out premultiplied by
 * alpha; depth is the distance to the first sample with non-zero opacity. */

typedef struct {
    float4 acc;      /* premultiplied colour and opacity so far */
    float t_first;   /* the first non-transparent sample, INFINITY until one */
} bcl_dvr_state;

inline bool bcl_dvr_init(bcl_dvr_state *s, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->acc = (float4)(0.0f);
    s->t_first = INFINITY;
    return false;
}

/* The segment ending at t, value v (vp: the one before): premultiplied RGBA, or a = 0. */
inline float4 bcl_dvr_segment(const bcl_ray *ray, float tp, float vp, float t, float v,
                              BCL_RAY_PARAMS) {
    /* segment / reference step: a full step's ratio is known (1 by default), only the
     * last segment, ending on the exit point, is shorter */
    float ratio = t == ray->t1 ? (t - tp) * view->composite.x : view->composite.w;
    float x = bcl_tf_index(view, v);
    if (view->tf_pre.z == 0.0f) {
        if (bcl_tf_beyond(view, x)) return (float4)(0.0f);   /* no lookup needed */
        float4 c = bcl_tf_at(tf, view, x);
        float alpha = ratio == 1.0f || c.w == 0.0f ? c.w : 1.0f - pow(1.0f - c.w, ratio);
        return (float4)(c.xyz * alpha, alpha);
    }
    if (isnan(vp)) vp = BCL_VALUE(ray->eye + tp * ray->dir);   /* skipping jumped it */
    float xp = bcl_tf_index(view, vp);
    if ((x <= view->tf_opaque.x && xp <= view->tf_opaque.x) ||
        (x >= view->tf_opaque.y && xp >= view->tf_opaque.y))
        return (float4)(0.0f);          /* the whole segment beyond the opaque entries */
    float4 c = bcl_tf_segment(pre, view, xp, x);
    if (ratio != view->composite.w && c.w > 0.0f) {   /* the shorter last segment */
        float alpha = 1.0f - pow(1.0f - fmin(c.w, 1.0f), ratio / view->composite.w);
        c *= alpha / c.w;
    }
    return c;
}

inline bool bcl_dvr_step(bcl_dvr_state *s, const bcl_ray *ray, float tp, float vp, float t,
                         float v, BCL_RAY_PARAMS) {
    float4 c = bcl_dvr_segment(ray, tp, vp, t, v, BCL_RAY_ARGS);
    if (c.w > 0.0f) {              /* transparent segments cost no gradient and add nothing */
        if (view->composite.z != 0.0f) {   /* light the segment's own colour */
            float3 n = bcl_normal(bcl_gradient(BCL_RAY_ARGS, ray->eye + t * ray->dir), ray->dir);
            float3 lit = bcl_blinn_phong(n, ray->dir, c.xyz / c.w, view->material);
            c = (float4)(clamp(lit, 0.0f, 1.0f) * c.w, c.w);
        }
        s->acc += (1.0f - s->acc.w) * c;
        if (s->t_first == INFINITY) s->t_first = t;
#ifndef BCL_NO_EARLY_EXIT
        return s->acc.w >= view->composite.y;
#endif
    }
    return false;
}

/* A block whose whole value range maps to zero opacity adds nothing. */
inline bool bcl_dvr_matters(const bcl_dvr_state *s, float2 range, BCL_RAY_PARAMS) {
    return !bcl_tf_transparent(tf_next, view, range);
}

/* Pre-integrated, a segment into a transparent sample may still be opaque. */
inline int bcl_dvr_pairs(__constant bcl_view *view) { return view->tf_pre.z != 0.0f; }

inline float4 bcl_dvr_finish(const bcl_dvr_state *s, const bcl_ray *ray, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->t_first;
    return s->acc;
}
