/* What the ray caster's pieces share (joined after the filter and the generated bcl_view,
 * before the mode's piece and the skeleton): the reconstructed value along a ray, its
 * gradient, the ray, and the parameter list every piece takes. */

#ifdef BCL_SIGNAL
#define BCL_VALUE(p) bcl_signal(p)
#else
#define BCL_VALUE(p) BCL_FILTER(BCL_VOLUME_ARGS, ((p) - view->origin.xyz) * view->inv_spacing.xyz)
#endif

/* The transfer function's table (modes dvr and mip): a 1-D RGBA image read with a linear
 * sampler (BCL_TF_IMAGE, where texture units filter in hardware) or a float4 buffer
 * interpolated by hand (rendering/tf.h); a mode without one gets a placeholder buffer.
 * tf_next[k] is the first entry >= k with non-zero opacity (K if none): the skipping test. */
#ifdef BCL_TF_IMAGE
#define BCL_TF_TYPE __read_only image1d_t
#else
#define BCL_TF_TYPE __global const float4 *restrict
#endif

/* Every piece takes the volume (for BCL_VALUE), the view and the transfer function: its
 * table, the next-opaque index, and the pre-integrated (P x P) table of segments. */
#define BCL_RAY_PARAMS BCL_VOLUME_PARAMS, __constant bcl_view *view, BCL_TF_TYPE tf, \
                       __global const int *restrict tf_next, __global const float4 *restrict pre
#define BCL_RAY_ARGS BCL_VOLUME_ARGS, view, tf, tf_next, pre

/* A ray inside the box: eye + t dir for t in [t0, t1] (world units), tnear the entry
 * distances of the three slabs (the face it entered through has tnear == t0). */
typedef struct {
    float3 eye, dir, tnear;
    float t0, t1;
} bcl_ray;

/* The gradient of the reconstruction at p (world units): the analytic signal's exact one,
 * or central differences through the same filter with offset view->march.z. */
inline float3 bcl_gradient(BCL_RAY_PARAMS, float3 p) {
#ifdef BCL_SIGNAL
    return bcl_signal_gradient(p);
#else
    float d = view->march.z;
    return (float3)(BCL_VALUE(p + (float3)(d, 0.0f, 0.0f)) - BCL_VALUE(p - (float3)(d, 0.0f, 0.0f)),
                    BCL_VALUE(p + (float3)(0.0f, d, 0.0f)) - BCL_VALUE(p - (float3)(0.0f, d, 0.0f)),
                    BCL_VALUE(p + (float3)(0.0f, 0.0f, d)) - BCL_VALUE(p - (float3)(0.0f, 0.0f, d)));
#endif
}
