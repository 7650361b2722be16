/* What the ray caster's pieces share (joined after the filter and the generated bcl_view,
 * before the mode's piece and the skeleton): the reconstructed value along a ray, its
 * gradient, the ray, and the parameter list every piece takes. Everything a piece runs per
 * sample is written in scalars (cl/common.h: the skeleton's loops over rays vectorize on
 * CPUs only without vector-typed values). */

/* The value at world (x, y, z): the analytic signal, or the filter at the position in
 * a-index units (bounded, so that lanes past their ray's end stay harmless). */
#ifdef BCL_SIGNAL
#define BCL_VALUE(X, Y, Z) bcl_signal((float3)(X, Y, Z))
#else
#define BCL_VALUE(X, Y, Z) BCL_FILTER_INDEX(BCL_VOLUME_ARGS, BCL_UPLOADED_POSITION(X, Y, Z))
#endif

/* World (x, y, z) as the position in the uploaded samples a filter takes (a-index units,
 * bounded). */
#define BCL_UPLOADED_POSITION(X, Y, Z) (float3)(                                         \
    bcl_clamp_position(bcl_uploaded_index((X), view->origin.x, view->inv_spacing.x,      \
                                          view->index_offset.x)),                        \
    bcl_clamp_position(bcl_uploaded_index((Y), view->origin.y, view->inv_spacing.y,      \
                                          view->index_offset.y)),                        \
    bcl_clamp_position(bcl_uploaded_index((Z), view->origin.z, view->inv_spacing.z,      \
                                          view->index_offset.z)))

/* World x to an index into the uploaded samples: the volume's a-index, less the whole
 * number of samples before the upload (a brick's first; 0 for the whole volume). Two
 * statements, so the subtraction is not fused with the product: the index is the whole
 * volume's, rounded once, then shifted exactly (0 <= offset <= index < 2^24), so a filter
 * that fetches at whole-number positions reads a brick as it reads the volume. */
inline float bcl_uploaded_index(float x, float origin, float inv_spacing, float offset) {
    float r = (x - origin) * inv_spacing;
    return r - offset;
}

/* The transfer function's table (modes dvr and mip): a 1-D RGBA image read with a linear
 * sampler (BCL_TF_IMAGE, where texture units filter in hardware) or a float buffer of K x 4
 * interpolated by hand (rendering/tf.h); a mode without one gets a placeholder buffer.
 * tf_next[k] is the first entry >= k with non-zero opacity (K if none): the skipping test. */
#ifdef BCL_TF_IMAGE
#define BCL_TF_TYPE __read_only image1d_t
#define BCL_TF_KERNEL_TYPE BCL_TF_TYPE
#else
#define BCL_TF_TYPE __global const float *
#define BCL_TF_KERNEL_TYPE __global const float *restrict
#endif
/* (restrict only on the kernel's parameters: inlining a helper's restrict parameter leaves
 * llvm.experimental.noalias.scope.decl calls, which Oclgrind cannot run) */

/* Every piece takes the volume (for BCL_VALUE), the view and the transfer function: its
 * table, the next-opaque index, and the pre-integrated (P x P x 4) table of segments. */
#define BCL_RAY_PARAMS BCL_VOLUME_PARAMS, __constant bcl_view *view, BCL_TF_TYPE tf, \
                       __global const int *tf_next, __global const float *pre
#define BCL_RAY_ARGS BCL_VOLUME_ARGS, view, tf, tf_next, pre

/* A ray inside the box: (ex, ey, ez) + t (dx, dy, dz) for t in [t0, t1] (world units). */
typedef struct {
    float ex, ey, ez, dx, dy, dz, t0, t1;
} bcl_ray;

/* The value at distance t along the ray. */
#define BCL_RAY_VALUE(RAY, T) \
    BCL_VALUE((RAY)->ex + (T) * (RAY)->dx, (RAY)->ey + (T) * (RAY)->dy, (RAY)->ez + (T) * (RAY)->dz)

/* The distances along the ray to the planes of the box from (lx, ly, lz) to (hx, hy, hz),
 * entering (*nx, *ny, *nz) and leaving (*fx, *fy, *fz) per axis (slabs; scalars, for the
 * vectorized loops). */
inline void bcl_ray_box(const bcl_ray *r, float lx, float ly, float lz, float hx, float hy,
                        float hz, float *nx, float *ny, float *nz, float *fx, float *fy,
                        float *fz) {
    float ix = 1.0f / r->dx, iy = 1.0f / r->dy, iz = 1.0f / r->dz;
    float ax = (lx - r->ex) * ix, bx = (hx - r->ex) * ix;
    float ay = (ly - r->ey) * iy, by = (hy - r->ey) * iy;
    float az = (lz - r->ez) * iz, bz = (hz - r->ez) * iz;
    *nx = fmin(ax, bx); *ny = fmin(ay, by); *nz = fmin(az, bz);
    *fx = fmax(ax, bx); *fy = fmax(ay, by); *fz = fmax(az, bz);
}

/* The ray through the pixel in column `col` of row `row` (the camera convention of
 * bcl.Camera): its unit direction, its entry and exit distances t0 <= t1 through the box
 * (slabs; the eye may be inside; t0 > t1 when it misses), and the distances to the three
 * entry planes (the face it entered through has that distance == t0), into *ray. */
inline void bcl_ray_through(__constant bcl_view *view, int col, int row, bcl_ray *ray,
                            float *nx, float *ny, float *nz) {
    int width = view->width, height = view->height;
    float tan_half = view->tan_half_fov;
    float x = (2.0f * (col + 0.5f) / width - 1.0f) * tan_half * view->aspect;
    float y = (1.0f - 2.0f * (row + 0.5f) / height) * tan_half;
    float fx = view->forward.x + x * view->right.x + y * view->up.x;
    float fy = view->forward.y + x * view->right.y + y * view->up.y;
    float fz = view->forward.z + x * view->right.z + y * view->up.z;
    float len = sqrt(fx * fx + fy * fy + fz * fz);
    bcl_ray r;   /* returned through *ray: a struct return is an sret pointer whose
                  * inlining leaves calls Oclgrind cannot run */
    r.ex = view->eye.x; r.ey = view->eye.y; r.ez = view->eye.z;
    r.dx = fx / len; r.dy = fy / len; r.dz = fz / len;
    float ox, oy, oz;   /* the exit planes' distances */
    bcl_ray_box(&r, view->box_lo.x, view->box_lo.y, view->box_lo.z, view->box_hi.x,
                view->box_hi.y, view->box_hi.z, nx, ny, nz, &ox, &oy, &oz);
    r.t0 = fmax(fmax(*nx, *ny), fmax(*nz, 0.0f));
    r.t1 = fmin(fmin(ox, oy), oz);
    *ray = r;
}

/* The part [*c0, *c1] of the ray inside the clip box (a brick; the whole box: t0, t1).
 * Neighbouring bricks compute their shared face's distance from the same numbers, so the
 * half-open parts [c0, c1) of a ray's bricks tile [t0, t1) with no gap and no overlap. */
inline void bcl_ray_clip(__constant bcl_view *view, const bcl_ray *r, float *c0, float *c1) {
    float nx, ny, nz, fx, fy, fz;
    bcl_ray_box(r, view->clip_lo.x, view->clip_lo.y, view->clip_lo.z, view->clip_hi.x,
                view->clip_hi.y, view->clip_hi.z, &nx, &ny, &nz, &fx, &fy, &fz);
    *c0 = fmax(fmax(nx, ny), fmax(nz, 0.0f));
    *c1 = fmin(fmin(fx, fy), fz);
}

/* The kind of gradient is a build-time choice (the renderer's `gradient` setting), so only
 * one of the two is compiled: BCL_EXACT_GRADIENT (built with BCL_DERIVATIVES=1) takes the
 * filter's own exact gradient, bcl_<name>_grad_index, one evaluation that also gives the
 * value; without it, central differences through the filter (six values). The analytic
 * signal's gradient is its own exact one either way. */
#if defined(BCL_EXACT_GRADIENT) && !defined(BCL_SIGNAL)
#define BCL_FILTER_GRAD_INDEX BCL_NAME3(bcl_, BCL_FILTER, _grad_index)

/* d[0] the value at world (x, y, z), d[1..3] its exact gradient in world units (each
 * derivative along axis i times inv_spacing_i: the chain rule through the a-index). */
inline void bcl_value_gradient(BCL_RAY_PARAMS, float x, float y, float z, float *d) {
    BCL_FILTER_GRAD_INDEX(BCL_VOLUME_ARGS, BCL_UPLOADED_POSITION(x, y, z), d);
    d[1] *= view->inv_spacing.x;
    d[2] *= view->inv_spacing.y;
    d[3] *= view->inv_spacing.z;
}
#endif

/* The gradient of the reconstruction at world (x, y, z), scalar by scalar: the analytic
 * signal's exact one, the filter's exact one (BCL_EXACT_GRADIENT), or central differences
 * through the same filter with offset view->gradient_delta (which leave its length
 * unscaled: only its direction shades). (The iso skeleton's phases take the same
 * differences one term per loop.) */
inline void bcl_gradient_at(BCL_RAY_PARAMS, float x, float y, float z, float *gx, float *gy,
                            float *gz) {
#ifdef BCL_SIGNAL
    float3 g = bcl_signal_gradient((float3)(x, y, z));
    *gx = g.x; *gy = g.y; *gz = g.z;
#elif defined(BCL_EXACT_GRADIENT)
    float d[4];
    bcl_value_gradient(BCL_RAY_ARGS, x, y, z, d);
    *gx = d[1]; *gy = d[2]; *gz = d[3];
#else
    float d = view->gradient_delta;
    *gx = BCL_VALUE(x + d, y, z) - BCL_VALUE(x - d, y, z);
    *gy = BCL_VALUE(x, y + d, z) - BCL_VALUE(x, y - d, z);
    *gz = BCL_VALUE(x, y, z + d) - BCL_VALUE(x, y, z - d);
#endif
}

/* The refinement and gradient functions of a mode that needs neither (dvr, mip): no passes
 * after the march, no gradient taken. */
#define BCL_PIECE_WITHOUT_REFINEMENT(MODE)                                                    \
    inline int bcl_##MODE##_refinements(__constant bcl_view *view) { return 0; }            \
    inline int bcl_##MODE##_refining(const bcl_##MODE##_state *s, int l) { return 0; }      \
    inline void bcl_##MODE##_refine(bcl_##MODE##_state *s, int l, const bcl_ray *ray,      \
                                    int pass, BCL_RAY_PARAMS) {}                            \
    inline int bcl_##MODE##_gradient(__constant bcl_view *view) { return 0; }              \
    inline float bcl_##MODE##_gradient_t(bcl_##MODE##_state *s, int l, const bcl_ray *ray, \
                                         BCL_RAY_PARAMS) { return ray->t0; }
