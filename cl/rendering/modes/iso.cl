/* Mode iso: the first hit of the iso-surface view->march.x (values >= iso are inside),
 * refined by view->march.w bisection steps, Blinn-Phong shaded in view->color; depth the
 * distance to the hit. An object cut by the box is closed there (the entry point counts). */

typedef struct {
    bool hit, cap;   /* cap: inside already at the entry point */
    float t;         /* the hit distance, INFINITY until a hit */
} bcl_iso_state;

inline bool bcl_iso_init(bcl_iso_state *s, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->hit = s->cap = v0 >= view->march.x;   /* inside at the entry point: the box closes it */
    s->t = s->hit ? ray->t0 : INFINITY;
    return s->hit;
}

inline bool bcl_iso_step(bcl_iso_state *s, const bcl_ray *ray, float tp, float vp, float t,
                         float v, BCL_RAY_PARAMS) {
    float iso = view->march.x;
    if (v >= iso && !s->hit) {
        s->hit = true;
        int refine_steps = (int)view->march.w;
        float lo = tp, hi = t, vlo = vp, vhi = v;
        if (refine_steps > 0 && isnan(vlo))   /* skipping jumped the sample before */
            vlo = BCL_VALUE(ray->eye + tp * ray->dir);
        for (int i = 0; i < refine_steps; ++i) {   /* bisection */
            float mid = 0.5f * (lo + hi);
            float vm = BCL_VALUE(ray->eye + mid * ray->dir);
            if (vm >= iso) { hi = mid; vhi = vm; } else { lo = mid; vlo = vm; }
        }
        s->t = refine_steps > 0
            ? lo + (hi - lo) * clamp((iso - vlo) / (vhi - vlo), 0.0f, 1.0f) : hi;
#ifndef BCL_NO_EARLY_EXIT
        return true;
#endif
    }
    return false;
}

/* A block all below the iso-value holds no hit. */
inline bool bcl_iso_matters(const bcl_iso_state *s, float2 range, BCL_RAY_PARAMS) {
    return range.y >= view->march.x;
}

/* A segment into a sample below the iso-value holds no first hit. */
inline int bcl_iso_pairs(__constant bcl_view *view) { return 0; }

inline float4 bcl_iso_finish(const bcl_iso_state *s, const bcl_ray *ray, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->t;
    if (!s->hit) return (float4)(0.0f);
    float3 p = ray->eye + s->t * ray->dir, n;
    if (s->cap && ray->t0 > 0.0f) {      /* the face of the box the ray entered through */
        float3 face = (float3)(ray->tnear.x == ray->t0, ray->tnear.y == ray->t0,
                               ray->tnear.z == ray->t0);
        n = -sign(ray->dir) * face;
    } else {
        n = bcl_normal(bcl_gradient(BCL_RAY_ARGS, p), ray->dir);
    }
    float3 rgb = bcl_blinn_phong(n, ray->dir, view->color.xyz, view->material);
    return (float4)(clamp(rgb, 0.0f, 1.0f), 1.0f);
}
