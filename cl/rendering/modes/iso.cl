/* Mode iso: the first hit of the iso-surface view->iso (values >= iso are inside),
 * refined by view->refine_steps bisection steps, Blinn-Phong shaded in view->color (or, in a
 * BCL_CURVATURE build, coloured by its principal curvatures: rendering/curvature.h); depth
 * the distance to the hit. An object cut by the box is closed there (the entry point counts). */

typedef struct {   /* per ray (lane [l]): */
    int hit[BCL_RAYS], cap[BCL_RAYS];   /* cap: inside already at the entry point */
    float lo[BCL_RAYS], hi[BCL_RAYS];   /* the bracket of the first crossing, then of its */
    float vlo[BCL_RAYS], vhi[BCL_RAYS];  /* bisection, and the values there */
    float t[BCL_RAYS];                  /* the hit distance (after the refinement) */
#ifdef BCL_CURVATURE
    float k1[BCL_RAYS], k2[BCL_RAYS];   /* the principal curvatures at the hit */
#endif
} bcl_iso_state;

inline int bcl_iso_init(bcl_iso_state *s, int l, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->hit[l] = s->cap[l] = v0 >= view->iso;   /* inside at the entry: the box closes it */
    s->lo[l] = s->hi[l] = s->t[l] = ray->t0;
    s->vlo[l] = s->vhi[l] = v0;
    return s->hit[l];
}

/* The first sample at or above iso: remember the bracket (the sample before and this). */
inline int bcl_iso_step(bcl_iso_state *s, int l, const bcl_ray *ray, float tp, float vp, float t,
                        float v, int live, BCL_RAY_PARAMS) {
    int cross = live & (v >= view->iso) & !s->hit[l];
    s->hit[l] |= cross;
    s->lo[l] = cross ? tp : s->lo[l];
    s->hi[l] = cross ? t : s->hi[l];
    s->vhi[l] = cross ? v : s->vhi[l];
#ifdef BCL_NO_EARLY_EXIT
    return 0;
#else
    return cross;
#endif
}

/* A block all below the iso-value holds no hit. */
inline int bcl_iso_matters(const bcl_iso_state *s, int l, float lo, float hi, BCL_RAY_PARAMS) {
    return hi >= view->iso;
}

/* A segment into a sample below the iso-value holds no first hit. */
inline int bcl_iso_pairs(__constant bcl_view *view) { return 0; }

/* The block test reads no ray state: skipping reads the host's distance field. */
inline int bcl_iso_skip_static(__constant bcl_view *view) { return 1; }

/* Refinement: pass 0 takes the value before the crossing (skipping may have jumped it),
 * passes 1..refine steps bisect the bracket. */
inline int bcl_iso_refinements(__constant bcl_view *view) {
    int steps = view->refine_steps;
    return steps > 0 ? steps + 1 : 0;
}
inline int bcl_iso_refining(const bcl_iso_state *s, int l) { return s->hit[l]; }

inline void bcl_iso_refine(bcl_iso_state *s, int l, const bcl_ray *ray, int pass, BCL_RAY_PARAMS) {
    float lo = s->lo[l], hi = s->hi[l];
    float mid = pass == 0 ? lo : 0.5f * (lo + hi);
    float vm = BCL_RAY_VALUE(ray, mid);
    int up = (pass > 0) & (vm >= view->iso);
    int down = (pass == 0) | !up;
    s->hi[l] = up ? mid : hi;
    s->vhi[l] = up ? vm : s->vhi[l];
    s->lo[l] = down ? mid : lo;
    s->vlo[l] = down ? vm : s->vlo[l];
}

/* The gradient is taken at the hit (at the entry point on a miss: finite, unused). */
inline int bcl_iso_gradient(__constant bcl_view *view) { return 1; }

inline float bcl_iso_gradient_t(bcl_iso_state *s, int l, const bcl_ray *ray, BCL_RAY_PARAMS) {
    float lo = s->lo[l], hi = s->hi[l], iso = view->iso;
    float t = s->cap[l] ? ray->t0
            : view->refine_steps > 0
            ? lo + (hi - lo) * clamp((iso - s->vlo[l]) / (s->vhi[l] - s->vlo[l]), 0.0f, 1.0f) : hi;
    s->t[l] = t;
    return s->hit[l] ? t : ray->t0;
}

#ifdef BCL_CURVATURE
inline void bcl_iso_curvatures(bcl_iso_state *s, int l, float k1, float k2) {
    s->k1[l] = k1;
    s->k2[l] = k2;
}
#endif

/* (nx, ny, nz): the distances to the ray's entry planes (bcl_ray_through), for a cap. */
inline float4 bcl_iso_finish(const bcl_iso_state *s, int l, const bcl_ray *ray, float gx, float gy,
                             float gz, float nx, float ny, float nz, float *depth,
                             BCL_RAY_PARAMS) {
    *depth = s->hit[l] ? s->t[l] : INFINITY;
    if (!s->hit[l]) return (float4)(0.0f);
    if (s->cap[l] && ray->t0 > 0.0f) {   /* the face of the box the ray entered through */
        gx = nx == ray->t0;
        gy = ny == ray->t0;
        gz = nz == ray->t0;
    }
#ifdef BCL_CURVATURE
    /* the curvature colormap (flat on a cap), lit by the head light's ambient and diffuse
     * terms so that the shape stays readable */
    float k1 = s->cap[l] ? 0.0f : s->k1[l], k2 = s->cap[l] ? 0.0f : s->k2[l];
    float r, g, b;
    bcl_curvature_colour(k1, k2, view->curvature_scale, view->curvature_lines, &r, &g, &b);
    float light = view->ambient + view->diffuse * bcl_head_light(gx, gy, gz, ray->dx, ray->dy,
                                                                 ray->dz);
    return (float4)(clamp(r * light, 0.0f, 1.0f), clamp(g * light, 0.0f, 1.0f),
                    clamp(b * light, 0.0f, 1.0f), 1.0f);
#else
    float r = view->color.x, g = view->color.y, b = view->color.z;
    bcl_blinn_phong(gx, gy, gz, ray->dx, ray->dy, ray->dz, (float4)(view->ambient,
                    view->diffuse, view->specular, view->shininess), &r, &g, &b);
    return (float4)(r, g, b, 1.0f);
#endif
}
