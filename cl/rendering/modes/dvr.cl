/* Mode dvr: front-to-back emission-absorption compositing through the transfer function.
 * Sample k stands for the segment from the previous sample to it; its opacity is corrected
 * for the segment's length, alpha' = 1 - (1 - alpha)^(length / reference step), with
 * view->composite = (1 / reference step, termination opacity, shade, step / reference step). The colour, optionally
 * Blinn-Phong shaded with the filter's gradient, comes out premultiplied by alpha; depth is
 * the distance to the first sample with non-zero opacity. */

typedef struct {
    float4 acc;      /* premultiplied colour and opacity so far */
    float t_first;   /* the first non-transparent sample, INFINITY until one */
} bcl_dvr_state;

inline bool bcl_dvr_init(bcl_dvr_state *s, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->acc = (float4)(0.0f);
    s->t_first = INFINITY;
    return false;
}

inline bool bcl_dvr_step(bcl_dvr_state *s, const bcl_ray *ray, float tp, float vp, float t,
                         float v, BCL_RAY_PARAMS) {
    float x = bcl_tf_index(view, v);
    if (bcl_tf_beyond(view, x)) return false;   /* transparent: no lookup, nothing added */
    float4 c = bcl_tf_at(tf, view, x);
    if (c.w > 0.0f) {              /* transparent samples cost no gradient and add nothing */
        /* segment / reference step: a full step's ratio is known (1 by default), only the
         * last segment, ending on the exit point, is shorter */
        float ratio = t == ray->t1 ? (t - tp) * view->composite.x : view->composite.w;
        float alpha = ratio == 1.0f ? c.w : 1.0f - pow(1.0f - c.w, ratio);
        float3 rgb = c.xyz;
        if (view->composite.z != 0.0f) {
            float3 n = bcl_normal(bcl_gradient(BCL_RAY_ARGS, ray->eye + t * ray->dir), ray->dir);
            rgb = clamp(bcl_blinn_phong(n, ray->dir, rgb, view->material), 0.0f, 1.0f);
        }
        float w = (1.0f - s->acc.w) * alpha;
        s->acc += (float4)(w * rgb, w);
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

inline float4 bcl_dvr_finish(const bcl_dvr_state *s, const bcl_ray *ray, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->t_first;
    return s->acc;
}
