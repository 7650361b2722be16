/* Skeleton: ray casting, one work-item per pixel. The loop is the same for every mode and
 * filter; the reconstruction is BCL_FILTER (or, with BCL_SIGNAL, the analytic signal,
 * rendering/ray.h), and what a ray does with its samples is the mode's piece
 * (rendering/modes/<BCL_MODE>.cl), joined just before this file. A piece provides
 *   bcl_<mode>_state                         what a ray carries
 *   bool   bcl_<mode>_init(s, ray, v0, ...)  the entry sample at ray.t0; true: ray finished
 *   bool   bcl_<mode>_step(s, ray, tp, vp, t, v, ...)  the sample at t after the one at tp
 *                                            (vp its value, NAN when skipping jumped it: a
 *                                            piece that needs it evaluates it); true: ray
 *                                            finished
 *   bool   bcl_<mode>_matters(s, range, ...) whether a block whose values lie in range
 *                                            (min, max) can change the result
 *   int    bcl_<mode>_pairs(view)            1 if the segment into a sample that cannot
 *                                            matter still may (its step reads vp, as a
 *                                            pre-integrated one): a jump then keeps it
 *   float4 bcl_<mode>_finish(s, ray, &depth, ...)  the pixel (premultiplied RGBA)
 * Rays that miss the box are transparent black at depth INFINITY.
 * Camera, volume placement and the modes' settings arrive in one __constant bcl_view, whose
 * typedef the host generates from its dtype (bcl/kernels/structs.py: VIEW_FIELDS).
 *
 * With BCL_SKIP, a ray jumps the samples in blocks that cannot matter to its mode
 * (rendering/skip.h); the samples it takes are the very ones it takes without. */

#define BCL_JOIN(a, b, c) a##b##c
#define BCL_PIECE_OF(mode, piece) BCL_JOIN(bcl_, mode, piece)
#define BCL_PIECE(piece) BCL_PIECE_OF(BCL_MODE, piece)

/* Sample k of n along the ray: equidistant from t0, the last one on the exit point. */
inline float bcl_sample_t(int k, int n, float t0, float t1, float step) {
    return k == n ? t1 : t0 + k * step;
}

/* Samples *k..k_last through the mode's step (tp, vp: the sample before); true when the
 * ray is finished, *k then at the sample that finished it. */
inline bool bcl_march(BCL_PIECE(_state) *s, const bcl_ray *ray, int *k, int k_last, int n,
                      float step, float *tp, float *vp, BCL_RAY_PARAMS) {
    for (; *k <= k_last; ++*k) {
        float t = bcl_sample_t(*k, n, ray->t0, ray->t1, step);
        float v = BCL_VALUE(ray->eye + t * ray->dir);
        if (BCL_PIECE(_step)(s, ray, *tp, *vp, t, v, BCL_RAY_ARGS)) return true;
        *tp = t;
        *vp = v;
    }
    return false;
}

__kernel void bcl_render(BCL_VOLUME_TYPE vol, int4 dims, __constant bcl_view *view,
                         __global const float2 *restrict blocks, BCL_TF_TYPE tf,
                         __global const int *restrict tf_next,
                         __global const float4 *restrict pre,
                         __global float4 *restrict rgba, __global float *restrict depth) {
    int col = get_global_id(0), row = get_global_id(1);
    int width = (int)view->image.x, height = (int)view->image.y;
    if (col >= width || row >= height) return;
    size_t pixel = (size_t)row * width + col;
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif

    /* The camera convention of bcl.Camera. */
    float tan_half = view->image.z;
    float x = (2.0f * (col + 0.5f) / width - 1.0f) * tan_half * view->image.w;
    float y = (1.0f - 2.0f * (row + 0.5f) / height) * tan_half;
    float3 eye = view->eye.xyz;
    float3 dir = normalize(view->forward.xyz + x * view->right.xyz + y * view->up.xyz);

    /* Clip the ray to the box (slabs); the eye may be inside. */
    float3 inv = 1.0f / dir;
    float3 ta = (view->box_lo.xyz - eye) * inv, tb = (view->box_hi.xyz - eye) * inv;
    float3 tnear = fmin(ta, tb), tfar = fmax(ta, tb);
    float t0 = fmax(fmax(tnear.x, tnear.y), fmax(tnear.z, 0.0f));
    float t1 = fmin(fmin(tfar.x, tfar.y), tfar.z);

    float4 color = (float4)(0.0f);
    float t_depth = INFINITY;
    if (t0 <= t1) {
        bcl_ray ray = {eye, dir, tnear, t0, t1};
        BCL_PIECE(_state) s;
        float step = view->march.y;
        float v0 = BCL_VALUE(eye + t0 * dir);
        if (!BCL_PIECE(_init)(&s, &ray, v0, BCL_RAY_ARGS)) {
            float tp = t0, vp = v0;
            int n = (int)ceil((t1 - t0) / step), k = 1;
#ifndef BCL_SKIP
            bcl_march(&s, &ray, &k, n, n, step, &tp, &vp, BCL_RAY_ARGS);
#else
            bcl_walk w = bcl_walk_start(view, eye, dir, t0);
            float inv_step = 1.0f / step;
            bool done = false;
            while (!done && k <= n) {
                /* march samples k..k_last, then go on after sample jump_to if it is ahead */
                int k_last = n, jump_to = 0;
                if (w.inside) {   /* else rounding left samples past the grid: march them */
                    k_last = bcl_last_sample_before(bcl_walk_exit(&w), t0, t1, inv_step, n);
                    if (k > k_last) {              /* no sample left in this block */
                        bcl_walk_next(&w);
                        continue;
                    }
                    if (!w.jumps ||
                        BCL_PIECE(_matters)(&s, blocks[w.index], BCL_RAY_ARGS)) {
                        bcl_walk_next(&w);
                    } else {
                        /* A run of blocks that cannot matter, joined across clean crossings:
                         * march the samples near its entry, jump those inside it; the ones
                         * near its exit go with the block that ended it (rendering/skip.h). */
                        float t_from = bcl_walk_from(&w), t_to;
                        do {
                            t_to = bcl_walk_to(&w);
                        } while (bcl_walk_next_clean(&w) && w.inside &&
                                 !BCL_PIECE(_matters)(&s, blocks[w.index], BCL_RAY_ARGS));
                        /* a piece whose step reads the sample before keeps the segment
                         * into the run: it may start outside */
                        int from = bcl_first_sample_after(t_from, t0, t1, inv_step, n) +
                                   BCL_PIECE(_pairs)(view);
                        jump_to = bcl_last_sample_before(t_to, t0, t1, inv_step, n);
                        if (from > jump_to) jump_to = 0;   /* too short to jump anything */
                        k_last = jump_to > 0 ? from - 1 : k - 1;
                    }
                }
                done = bcl_march(&s, &ray, &k, k_last, n, step, &tp, &vp, BCL_RAY_ARGS);
                if (!done && jump_to >= k) {
                    k = jump_to + 1;
                    tp = bcl_sample_t(jump_to, n, t0, t1, step);
                    vp = NAN;
                }
            }
#endif
        }
        color = BCL_PIECE(_finish)(&s, &ray, &t_depth, BCL_RAY_ARGS);
    }
    rgba[pixel] = color;
#ifdef BCL_COUNT_FETCHES
    depth[pixel] = (float)count;   /* the pixel's texture lookups instead (benchmarks) */
#else
    depth[pixel] = t_depth;
#endif
}
