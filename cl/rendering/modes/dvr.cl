/* Mode dvr: front-to-back emission-absorption compositing through the transfer function.
 * Sample k stands for the segment from the previous sample to it. The table the kernel
 * reads is already corrected for a full step (the host: alpha' = 1 - (1 - alpha)^(step /
 * reference step) per entry, bcl.TransferFunction.for_step), or, pre-integrated
 * (BCL_PREINTEGRATED), holds the RGBA of full-step segments running from the value before to
 * this one (Engel et al. 2001); view->inv_reference_step = 1 / reference step,
 * view->termination the opacity a ray stops at, view->step_ratio = step / reference step. With BCL_SHADE the colour is Blinn-Phong shaded with the
 * gradient (rendering/ray.h: the filter's exact one under BCL_EXACT_GRADIENT, else central
 * differences). Out: premultiplied by alpha; depth the distance to the first sample
 * with non-zero opacity.
 *
 * The last segment, ending on the exit point, is shorter than a step: the march only keeps
 * it, and finish composites it with its own correction, 1 - (1 - alpha)^(length / step).
 * So the per-sample loop holds no power (PoCL's exp2 and log2 stop it vectorizing). */

#if defined(BCL_SHADE) && defined(BCL_EXACT_GRADIENT) && !defined(BCL_SIGNAL)
/* Shaded with the filter's exact gradient: the skeleton's march takes each sample's value
 * and gradient from one call and hands the gradient over (bcl_dvr_sample_gradient) */
#define BCL_MARCH_GRADIENT
#endif

typedef struct {   /* per ray (lane [l]): */
    float r[BCL_RAYS], g[BCL_RAYS], b[BCL_RAYS], a[BCL_RAYS];   /* premultiplied, so far */
    float t_first[BCL_RAYS];       /* the first non-transparent sample, INFINITY until one */
    float lr[BCL_RAYS], lg[BCL_RAYS], lb[BCL_RAYS], la[BCL_RAYS];   /* the last segment as */
    float last[BCL_RAYS];          /* a full step (premultiplied); its length in steps, or 0 */
#ifdef BCL_MARCH_GRADIENT
    float gx[BCL_RAYS], gy[BCL_RAYS], gz[BCL_RAYS];   /* the gradient at the next sample */
#endif
} bcl_dvr_state;

#ifdef BCL_MARCH_GRADIENT
inline void bcl_dvr_sample_gradient(bcl_dvr_state *s, int l, float gx, float gy, float gz) {
    s->gx[l] = gx; s->gy[l] = gy; s->gz[l] = gz;
}
#endif

inline int bcl_dvr_init(bcl_dvr_state *s, int l, const bcl_ray *ray, float v0, BCL_RAY_PARAMS) {
    s->r[l] = s->g[l] = s->b[l] = s->a[l] = 0.0f;
    s->lr[l] = s->lg[l] = s->lb[l] = s->la[l] = s->last[l] = 0.0f;
    s->t_first[l] = INFINITY;
    return 0;
}

/* The premultiplied RGBA of the full-step segment ending at value v (vp: the one before). */
inline void bcl_dvr_segment(float vp, float v, float *r, float *g, float *b, float *a,
                            BCL_RAY_PARAMS) {
    float x = bcl_tf_index(view, v);
#ifndef BCL_PREINTEGRATED
    bcl_tf_at(tf, view, x, r, g, b, a);
    *a = bcl_tf_beyond(view, x) ? 0.0f : *a;
    float keep = *a;
#else
    float xp = bcl_tf_index(view, vp);
    bcl_tf_segment(pre, view, xp, x, r, g, b, a);
    int clear = ((x <= view->tf_clear_below) & (xp <= view->tf_clear_below)) |
                ((x >= view->tf_clear_above) & (xp >= view->tf_clear_above));
    float keep = clear ? 0.0f : 1.0f;   /* the segment beyond the opaque entries */
    *a *= keep;
#endif
    *r *= keep; *g *= keep; *b *= keep;
}

inline int bcl_dvr_step(bcl_dvr_state *s, int l, const bcl_ray *ray, float tp, float vp, float t,
                        float v, int live, BCL_RAY_PARAMS) {
    float c0, c1, c2, c3;   /* premultiplied RGBA (scalars: an array here became a memcpy) */
    bcl_dvr_segment(vp, v, &c0, &c1, &c2, &c3, BCL_RAY_ARGS);
#ifdef BCL_SHADE
    {   /* light the segment's own colour (every lane: a branch here stops vectorizing) */
        float gx, gy, gz, inv = c3 > 0.0f ? 1.0f / c3 : 0.0f;
        float r = c0 * inv, g = c1 * inv, b = c2 * inv;
#ifdef BCL_MARCH_GRADIENT
        gx = s->gx[l]; gy = s->gy[l]; gz = s->gz[l];
#else
        bcl_gradient_at(BCL_RAY_ARGS, ray->ex + t * ray->dx, ray->ey + t * ray->dy,
                        ray->ez + t * ray->dz, &gx, &gy, &gz);
#endif
        bcl_blinn_phong(gx, gy, gz, ray->dx, ray->dy, ray->dz, (float4)(view->ambient,
                        view->diffuse, view->specular, view->shininess), &r, &g, &b);
        c0 = r * c3; c1 = g * c3; c2 = b * c3;
    }
#endif
    int last = t == ray->t1, seen = live & (c3 > 0.0f);
    float w = (live & !last) ? 1.0f - s->a[l] : 0.0f;   /* a full step: composite it now */
    s->r[l] += w * c0; s->g[l] += w * c1; s->b[l] += w * c2; s->a[l] += w * c3;
    /* the last: keep it for finish (blended, not selected: a selected store here is a
     * masked one in the vector loop, which stops it vectorizing; exact, all finite) */
    float keep = live & last ? 1.0f : 0.0f, old = 1.0f - keep;
    s->lr[l] = keep * c0 + old * s->lr[l];
    s->lg[l] = keep * c1 + old * s->lg[l];
    s->lb[l] = keep * c2 + old * s->lb[l];
    s->la[l] = keep * c3 + old * s->la[l];
    s->last[l] = keep * ((t - tp) * view->inv_reference_step / view->step_ratio) + old * s->last[l];
    s->t_first[l] = (seen & (s->t_first[l] == INFINITY)) ? t : s->t_first[l];
#ifdef BCL_NO_EARLY_EXIT
    return 0;
#else
    return live & !last & (s->a[l] >= view->termination);
#endif
}

/* A block whose whole value range maps to zero opacity adds nothing. */
inline int bcl_dvr_matters(const bcl_dvr_state *s, int l, float lo, float hi, BCL_RAY_PARAMS) {
    return !bcl_tf_transparent(tf_next, view, lo, hi);
}

/* Pre-integrated, a segment into a transparent sample may still be opaque. */
inline int bcl_dvr_pairs(__constant bcl_view *view) {
#ifdef BCL_PREINTEGRATED
    return 1;
#else
    return 0;
#endif
}

/* The block test reads no ray state: skipping reads the host's distance field. */
inline int bcl_dvr_skip_static(__constant bcl_view *view) { return 1; }

BCL_PIECE_WITHOUT_REFINEMENT(dvr)

inline float4 bcl_dvr_finish(const bcl_dvr_state *s, int l, const bcl_ray *ray, float gx, float gy,
                             float gz, float nx, float ny, float nz, float *depth,
                             BCL_RAY_PARAMS) {
    float4 acc = (float4)(s->r[l], s->g[l], s->b[l], s->a[l]);
    if (s->la[l] > 0.0f) {   /* the last segment, corrected for its length */
        float alpha = s->last[l] == 1.0f ? s->la[l]
                    : 1.0f - pow(1.0f - fmin(s->la[l], 1.0f), s->last[l]);
        float4 c = (float4)(s->lr[l], s->lg[l], s->lb[l], s->la[l]);
        acc += (1.0f - acc.w) * (alpha / s->la[l]) * c;
    }
    *depth = s->t_first[l];
    return acc;
}
