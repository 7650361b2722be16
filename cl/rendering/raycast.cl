/* Skeleton: ray casting, the same loops for every mode and filter. The reconstruction is
 * BCL_FILTER (or, with BCL_SIGNAL, the analytic signal: rendering/ray.h); what a ray does
 * with its samples is the mode's piece (rendering/modes/<BCL_MODE>.cl), joined just before
 * this file. A piece provides, in scalars (its per-sample code runs in the vectorized
 * loops):
 *   bcl_<mode>_state                          what the rays carry: a struct of arrays
 *                                             [BCL_RAYS], ray l's at [l] (contiguous per
 *                                             field, as the vectorized loops need); every
 *                                             function below takes (s, l, ...)
 *   int   _init(s, ray, v0, ...)              the entry sample at ray.t0; 1: ray finished
 *   int   _step(s, ray, tp, vp, t, v, live, ...)  the sample at t after the one at tp (vp
 *                                             its value; when skipping jumped it, NAN,
 *                                             or for a piece that pairs its value); a lane
 *                                             that is not `live` must leave s as it is;
 *                                             1: ray finished
 *   int   _matters(s, lo, hi, ...)            whether a block whose values lie in [lo, hi]
 *                                             can change the result
 *   int   _pairs(view)                        1 if the segment into a sample that cannot
 *                                             matter still may (its step reads vp, as a
 *                                             pre-integrated one): a jump then keeps it
 *   int   _skip_static(view)                  1 if _matters reads no ray state: skipping
 *                                             then reads the host's distance field, made
 *                                             from _matters over every block
 *                                             (bcl_block_matters); 0: each ray tests its
 *                                             own block with its state
 *   int   _refinements(view), _refining(s), _refine(s, ray, pass, ...)
 *                                             passes after the march, for packets with a
 *                                             refining ray (iso: the bisection; the other
 *                                             lanes' results are discarded)
 *   int   _gradient(view), float _gradient_t(s, ray, ...)
 *                                             whether the skeleton then takes the
 *                                             gradient, and where along the ray
 *   void  _sample_gradient(s, l, gx, gy, gz)  only where the piece defines
 *                                             BCL_MARCH_GRADIENT (it shades every sample
 *                                             with the exact gradient: dvr shaded): the
 *                                             gradient at the sample the next _step gets,
 *                                             from the same call as its value
 *   void  _curvatures(s, l, k1, k2)          only in a BCL_CURVATURE build (iso's
 *                                             curvature shading): the principal curvatures
 *                                             at the gradient's point, before the finish
 *   float4 _finish(s, ray, gx, gy, gz, nx, ny, nz, &depth, ...)
 *                                             the pixel (premultiplied RGBA); (nx, ny, nz)
 *                                             the entry planes' distances (bcl_ray_through)
 * Rays that miss the box are transparent black at depth INFINITY.
 *
 * A launch takes only the samples in the clip box (view->clip_lo..clip_hi; the whole box for
 * a whole frame): a brick of a bricked volume (bcl/rendering/bricks.py), whose samples are
 * uploaded from view->index_offset on. Its rays are still the whole box's, sample for
 * sample; a brick takes those at distances in [c0, c1) (bcl_ray_clip; the last one, on the
 * exit, too where c1 reaches it), starting from the sample before its first as the mode's
 * entry. A ray that the mode finishes at that entry sample (iso: already inside) was
 * finished by a brick in front: the brick shows nothing there.
 *
 * Each work-item casts BCL_RAYS rays, a packet of BCL_PACKET_COLS x BCL_PACKET_ROWS pixels
 * (the packets in row-major order, each band of packet rows from the image's left; lanes
 * row by row within a packet): the SIMD width where these loops vectorize (buffer storage
 * on PoCL's CPU devices), else one. A lane past the image's right or bottom edge casts the
 * edge's pixel and its result is discarded. The work is in phases, each a loop over the
 * rays (lanes) that CPU compilers vectorize (cl/common.h): set-up and entry value; the
 * march, one sample of every ray per round (each ray its own sample number: with
 * skipping, rays jump apart); the refinement passes; the gradient (one term per loop);
 * the finish (scalar). Per ray it computes exactly what one ray per
 * work-item would: the same samples, values and result. A lane with nothing to do computes
 * on harmless positions and its result is discarded.
 *
 * With BCL_SKIP a ray jumps the samples in cubes of blocks that cannot matter to its mode
 * (rendering/skip.h), each lane on its own: a vectorized loop of its own, run before a round
 * only where some lane needs to look at the grid, then the round takes its sample. The
 * samples it takes are the very ones it takes without skipping.
 *
 * Camera, volume placement and the modes' settings arrive in one __constant bcl_view, whose
 * typedef the host generates from its dtype (bcl/rendering/view.py: the frame's fields and
 * each mode's settings' fields, by name). */
#ifdef __clang__
#pragma clang attribute pop   /* pushed in common.h: the helpers are inlined, not the kernel */
#endif

#ifndef BCL_RAYS   /* rays per work-item, set by the host (bcl.Renderer.rays) */
#define BCL_RAYS 1
#endif
#ifndef BCL_PACKET_COLS   /* a packet's pixels per image row (bcl.Renderer.packet) */
#define BCL_PACKET_COLS BCL_RAYS
#endif
#define BCL_PACKET_ROWS (BCL_RAYS / BCL_PACKET_COLS)

#define BCL_JOIN(a, b, c) a##b##c
#define BCL_PIECE_OF(mode, piece) BCL_JOIN(bcl_, mode, piece)
#define BCL_PIECE(piece) BCL_PIECE_OF(BCL_MODE, piece)
typedef BCL_PIECE(_state) bcl_state;

/* Sample k of n along the ray: equidistant from t0, the last one on the exit point. */
inline float bcl_sample_t(int k, int n, float t0, float t1, float step) {
    return k == n ? t1 : t0 + k * step;
}

/* The first of samples 0..n at or after distance c, n + 1 if none: estimated, then put
 * right by the samples' own distances (so every brick of a ray splits the one sequence of
 * samples at the same places). */
inline int bcl_first_sample_from(float c, int n, float t0, float t1, float step) {
    int k = convert_int(clamp(ceil((c - t0) / step), 0.0f, n + 1.0f));
    k -= (k > 0) & (bcl_sample_t(max(k - 1, 0), n, t0, t1, step) >= c);
    k += (k <= n) & (bcl_sample_t(k, n, t0, t1, step) < c);
    return k;
}

#ifdef BCL_SKIP
/* Which blocks can matter to the mode, one per work-item (1: it can), from the piece's own
 * `_matters` over each block's range: the host makes the distance field (rendering/skip.h)
 * from it. Only for a piece whose test reads no ray state (`_skip_static`; the state handed
 * over is never read); for the others every block matters (they test their own block). */
__kernel void bcl_block_matters(BCL_VOLUME_KERNEL_PARAMS, __constant bcl_view *view,
                                __global const float2 *restrict blocks, BCL_TF_KERNEL_TYPE tf,
                                __global const int *restrict tf_next,
                                __global const float *restrict pre,
                                __global uchar *restrict matters) {
    int i = get_global_id(0);
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif
    bcl_state unread;
    float2 range = blocks[i];
    matters[i] = !BCL_PIECE(_skip_static)(view) ||
                 BCL_PIECE(_matters)(&unread, 0, range.x, range.y, BCL_RAY_ARGS);
}
#endif

#ifdef BCL_SKIP
#ifdef __clang__
#pragma clang attribute push (__attribute__((always_inline)), apply_to = function)
#endif
/* Ray l, whose next sample is *k, looks at the grid where `looks` (rendering/skip.h): jumps
 * the samples of the cube around it that cannot matter (*tp, *vp: the sample before, NAN
 * for its value; *steps 0 where a piece that pairs lands on the cube's last sample, taken
 * only as the one before the next) and sets where it looks again (*tc). Scalars only: it
 * runs in a vectorized loop. */
inline void bcl_look(bcl_state *s, int l, int looks, int *k_, float *tp, float *vp, float *tc,
                    int *steps, int n, int end, float t0, float t1, float step, float ex,
                    float ey, float ez, float qx, float qy, float qz, float ix, float iy,
                    float iz, __global const float2 *blocks, __global const int *dist,
                    BCL_RAY_PARAMS) {
    int k = *k_;
    float tk = bcl_sample_t(k, n, t0, t1, step);
    float bx = bcl_skip_block(ex + tk * qx, view->block_count.x - 1.0f);
    float by = bcl_skip_block(ey + tk * qy, view->block_count.y - 1.0f);
    float bz = bcl_skip_block(ez + tk * qz, view->block_count.z - 1.0f);
    int nbx = convert_int(view->block_count.x), nby = convert_int(view->block_count.y);
    int index = (convert_int(bz) * nby + convert_int(by)) * nbx + convert_int(bx);
    /* d > 0: the cube of radius d - 1 cannot matter; d < 0: that of radius -d - 1 all does
     * (a piece whose test reads the ray's state tests its own block: radius 0) */
    float d = BCL_PIECE(_skip_static)(view) ? (float)dist[index]
            : BCL_PIECE(_matters)(s, l, blocks[index].x, blocks[index].y, BCL_RAY_ARGS)
            ? -1.0f : 1.0f;
    float t_from, t_to, t_exit, inv_step = 1.0f / step, radius = (d < 0.0f ? -d : d) - 1.0f;
    bcl_skip_cube(view, bx, by, bz, radius, ex, ey, ez, qx, qy, qz, ix, iy, iz, &t_from, &t_to,
                  &t_exit);
    int from = bcl_first_sample_after(t_from, t0, t1, inv_step, n);
    int to = bcl_last_sample_before(t_to, t0, t1, inv_step, n);
    /* A piece that pairs keeps the segment into the cube (its first sample's step); the
     * segments between two of the cube's samples are transparent, so it lands on the cube's
     * last sample, taken without its step as the one before the next (or past the clip
     * box's end, where the cube reaches it). */
    int pairs = BCL_PIECE(_pairs)(view);
    int empty = looks & (d > 0.0f);
    int jump = empty & (k >= from + pairs) & (k <= to);
    int past = to > end;
    to = min(to, end);
    k = jump ? (pairs ? to + past : to + 1) : k;
    *k_ = k;
    *tp = jump ? bcl_sample_t(k - 1, n, t0, t1, step) : *tp;
    *vp = jump ? NAN : *vp;
    *steps = looks ? !(jump & pairs) : *steps;
    /* next: past an empty cube's entry margin where it is not in yet, else out of the cube */
    *tc = !looks ? *tc : (empty & (k < from)) ? t_from : t_exit;
}
#ifdef __clang__
#pragma clang attribute pop   /* inlined into the vectorized loop, like common.h's helpers */
#endif
#endif

__kernel void bcl_render(BCL_VOLUME_KERNEL_PARAMS, __constant bcl_view *view,
                         __global const float2 *restrict blocks,
                         __global const int *restrict dist, BCL_TF_KERNEL_TYPE tf,
                         __global const int *restrict tf_next,
                         __global const float *restrict pre,
                         __global float4 *restrict rgba, __global float *restrict depth,
                         int first_item) {
    int width = view->width, height = view->height;
    int across = (width + BCL_PACKET_COLS - 1) / BCL_PACKET_COLS;   /* packets per band */
    /* the packet: a tile's launch starts at first_item, not at a global offset (PoCL
     * compiles a second copy of the kernel for launches with an offset) */
    int item = (int)get_global_id(0) + first_item;
    int col0 = item % across * BCL_PACKET_COLS;
    int row0 = item / across * BCL_PACKET_ROWS;
    if (row0 >= height) return;
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif
    float step = view->step;

    /* Per ray: the ray (eye uniform), its samples n, the next one k, finished, the sample
     * before (tp, vp), the mode's state. */
    float dxs[BCL_RAYS], dys[BCL_RAYS], dzs[BCL_RAYS], t0s[BCL_RAYS], t1s[BCL_RAYS];
    float tps[BCL_RAYS], vps[BCL_RAYS], tgs[BCL_RAYS], nxs[BCL_RAYS], nys[BCL_RAYS], nzs[BCL_RAYS];
    float c0s[BCL_RAYS], c1s[BCL_RAYS];   /* the part in the clip box */
    float gs[3][BCL_RAYS];   /* the gradient at the hit, by axis */
    int ns[BCL_RAYS], ks[BCL_RAYS], dones[BCL_RAYS];
    int ends[BCL_RAYS];   /* the last sample in the clip box */
    int pixel_of[BCL_RAYS];   /* the pixel a ray's result goes to, -1 past the image */
    bcl_state states;   /* the mode's, a struct of arrays: lane l at [l] */

    /* Set-up: the ray and, where it enters the box, the mode's start. A packet whose rays
     * all miss skips the march. */
    int live = 0;
    BCL_VECTORIZE
    for (int l = 0; l < BCL_RAYS; ++l) {
        float nx, ny, nz;
        bcl_ray ray;
        float c0, c1;
        int col = col0 + l % BCL_PACKET_COLS, row = row0 + l / BCL_PACKET_COLS;
        bcl_ray_through(view, min(col, width - 1), min(row, height - 1), &ray, &nx, &ny, &nz);
        pixel_of[l] = ((col < width) & (row < height)) ? row * width + col : -1;
        bcl_ray_clip(view, &ray, &c0, &c1);
        c0s[l] = c0; c1s[l] = c1;
        dxs[l] = ray.dx; dys[l] = ray.dy; dzs[l] = ray.dz; t0s[l] = ray.t0; t1s[l] = ray.t1;
        nxs[l] = nx; nys[l] = ny; nzs[l] = nz;   /* for the finish */
        live |= ray.t0 <= ray.t1;
    }
    int more = 0;
    if (live) {
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            bcl_ray ray = {view->eye.x, view->eye.y, view->eye.z, dxs[l], dys[l], dzs[l],
                           t0s[l], t1s[l]};
            int inside = ray.t0 <= ray.t1;
            int n = convert_int(ceil(inside ? (ray.t1 - ray.t0) / step : 0.0f));
            /* in float32, sample n - 1 can round onto t1: then it is the last one */
            n -= (n > 1) & (ray.t0 + (n - 1) * step >= ray.t1);
            /* the clip box's samples: first..end; the exit one where [c0, c1] reaches it (a
             * ray with t0 == t1 has only that one) */
            float c0 = c0s[l], c1 = c1s[l];
            int from = bcl_first_sample_from(c0, n, ray.t0, ray.t1, step);
            int end = (c1 >= ray.t1) & ((c0 < c1) | (ray.t0 >= ray.t1)) ? n
                    : bcl_first_sample_from(c1, n, ray.t0, ray.t1, step) - 1;
            int k = max(from, 1);   /* the first sample marched; the one before is the entry */
            bcl_ray entry = ray;
            entry.t0 = inside ? bcl_sample_t(k - 1, n, ray.t0, ray.t1, step) : ray.t0;
            float v0 = BCL_RAY_VALUE(&ray, entry.t0);
            int done = BCL_PIECE(_init)(&states, l, &entry, v0, BCL_RAY_ARGS) | !inside;
            /* nothing in the clip box, or finished at an entry in front of it: no pixel */
            int shows = inside & (from <= end) & !(done & (from > 0));
            t1s[l] = shows ? ray.t1 : -1.0f;   /* a miss (t0 >= 0), with finite positions */
            done |= !shows;
            ns[l] = n; ks[l] = k; ends[l] = end; dones[l] = done; tps[l] = entry.t0; vps[l] = v0;
            more |= !done & (k <= end);
        }
    }

#ifdef BCL_SKIP
    /* The rays in the skipping grid's block units (rendering/skip.h): q = q_eye + t q_dir,
     * q_inv = 1 / q_dir (0 on parallel axes). A denormal component counts as parallel: its
     * reciprocal would be infinite (and the slab's bounds NaN), and over any ray's length it
     * moves the position by far less than the margin. */
    float3 q_eye = bcl_skip_q_eye(view);
    float qex = q_eye.x, qey = q_eye.y, qez = q_eye.z;
    float qdx[BCL_RAYS], qdy[BCL_RAYS], qdz[BCL_RAYS], qix[BCL_RAYS], qiy[BCL_RAYS],
          qiz[BCL_RAYS];
    BCL_VECTORIZE
    for (int l = 0; l < BCL_RAYS; ++l) {
        float qx = dxs[l] * view->inv_spacing.x / view->block_cells.x;
        float qy = dys[l] * view->inv_spacing.y / view->block_cells.y;
        float qz = dzs[l] * view->inv_spacing.z / view->block_cells.z;
        qx = fabs(qx) < FLT_MIN ? 0.0f : qx;
        qy = fabs(qy) < FLT_MIN ? 0.0f : qy;
        qz = fabs(qz) < FLT_MIN ? 0.0f : qz;
        qdx[l] = qx; qdy[l] = qy; qdz[l] = qz;
        qix[l] = qx == 0.0f ? 0.0f : 1.0f / qx;
        qiy[l] = qy == 0.0f ? 0.0f : 1.0f / qy;
        qiz[l] = qz == 0.0f ? 0.0f : 1.0f / qz;
    }
    float tcs[BCL_RAYS];   /* where the ray looks at the grid again */
    int steps[BCL_RAYS];   /* 0: its next sample is taken only as the one before the next */
    for (int l = 0; l < BCL_RAYS; ++l) {
        tcs[l] = -INFINITY;
        steps[l] = 1;
    }
    int look = 1;
#endif

    /* The march: a round takes the next sample of every ray that has one. With skipping, a
     * ray looks at the grid where it enters a block (tcs): it jumps the samples of the cube
     * of blocks around its next sample that cannot matter (rendering/skip.h), then takes the
     * sample after them in the same round. A round's look is a loop of its own, run only
     * where some ray needs one: in the march's loop it would cost every round about as much
     * as a sample. (The round counter and the break keep LLVM from merging this loop with
     * the one over rays, which drops the latter's vectorize pragma.) */
    for (int round = 0; more; ++round) {
#ifdef BCL_SKIP
        if (look) {
            BCL_VECTORIZE
            for (int l = 0; l < BCL_RAYS; ++l) {
                int k = ks[l], steps_ = 1;
                float tp = tps[l], vp = vps[l], tc = tcs[l];
                float tk = bcl_sample_t(k, ns[l], t0s[l], t1s[l], step);
                bcl_look(&states, l, !dones[l] & (k <= ends[l]) & (tk >= tc), &k, &tp, &vp, &tc,
                         &steps_, ns[l], ends[l], t0s[l], t1s[l], step, qex, qey, qez, qdx[l],
                         qdy[l], qdz[l], qix[l], qiy[l], qiz[l], blocks, dist, BCL_RAY_ARGS);
                ks[l] = k; tps[l] = tp; vps[l] = vp; tcs[l] = tc; steps[l] = steps_;
            }
            look = 0;
        }
#endif
        more = 0;
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            bcl_ray ray = {view->eye.x, view->eye.y, view->eye.z, dxs[l], dys[l], dzs[l],
                           t0s[l], t1s[l]};
            int k = ks[l], n = ns[l], done = dones[l], end = ends[l];
            int go = !done & (k <= end);
#ifdef BCL_SKIP
            int live = go & steps[l];
#else
            int live = go;
#endif
            float t = bcl_sample_t(k, n, ray.t0, ray.t1, step);
#ifdef BCL_MARCH_GRADIENT
            float d[4];   /* the value and its exact gradient from one call */
            bcl_value_gradient(BCL_RAY_ARGS, ray.ex + t * ray.dx, ray.ey + t * ray.dy,
                               ray.ez + t * ray.dz, d);
            float v = d[0];
            BCL_PIECE(_sample_gradient)(&states, l, d[1], d[2], d[3]);
#else
            float v = BCL_RAY_VALUE(&ray, t);
#endif
            done |= BCL_PIECE(_step)(&states, l, &ray, tps[l], vps[l], t, v, live, BCL_RAY_ARGS) &
                    live;
            tps[l] = go ? t : tps[l];
            vps[l] = go ? v : vps[l];
            k += go;
            ks[l] = k;
            dones[l] = done;
            more |= !done & (k <= end);
#ifdef BCL_SKIP
            steps[l] = 1;
            look |= !done & (k <= end) & (bcl_sample_t(k, n, ray.t0, ray.t1, step) >= tcs[l]);
#endif
        }
        if (!more) break;
    }

    /* The refinement passes and the gradient, for packets with a ray that needs them. */
    int refining = 0;
    for (int l = 0; l < BCL_RAYS && live; ++l)
        refining |= (t0s[l] <= t1s[l]) & BCL_PIECE(_refining)(&states, l);
    if (refining) {
        int passes = BCL_PIECE(_refinements)(view);
        for (int pass = 0; pass < passes; ++pass) {
            BCL_VECTORIZE
            for (int l = 0; l < BCL_RAYS; ++l) {
                bcl_ray ray = {view->eye.x, view->eye.y, view->eye.z, dxs[l], dys[l], dzs[l],
                               t0s[l], t1s[l]};
                BCL_PIECE(_refine)(&states, l, &ray, pass, BCL_RAY_ARGS);
            }
        }
    }
    for (int l = 0; l < BCL_RAYS; ++l)
        gs[0][l] = gs[1][l] = gs[2][l] = 0.0f;
    if (refining && BCL_PIECE(_gradient)(view)) {
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            bcl_ray ray = {view->eye.x, view->eye.y, view->eye.z, dxs[l], dys[l], dzs[l],
                           t0s[l], t1s[l]};
            tgs[l] = BCL_PIECE(_gradient_t)(&states, l, &ray, BCL_RAY_ARGS);
        }
#ifdef BCL_SIGNAL
        for (int l = 0; l < BCL_RAYS; ++l) {   /* sin and cos are calls: a scalar loop */
            float t = tgs[l], ex = view->eye.x, ey = view->eye.y, ez = view->eye.z;
            bcl_gradient_at(BCL_RAY_ARGS, ex + t * dxs[l], ey + t * dys[l], ez + t * dzs[l],
                            &gs[0][l], &gs[1][l], &gs[2][l]);
        }
#else
        /* Central differences, g = value(p + d e_i) - value(p - d e_i) per axis: six terms,
         * one value per vector loop, in a loop over the terms that stays a loop (nounroll):
         * the filter's code is compiled once, not six times (a cubic filter's iso program
         * compiles in about half the time), at one loop's overhead per term. (With two
         * cubic filters' worth of loads in one vector loop, LLVM's dependence analysis
         * gives up.) The exact gradient (BCL_EXACT_GRADIENT): one term, the filter's
         * gradient function, all three components from one call; with BCL_CURVATURE
         * (rendering/curvature.h) its Hessian function, which also gives the gradient, and
         * from them the principal curvatures, handed to the piece. */
#ifdef BCL_EXACT_GRADIENT
#define BCL_GRADIENT_TERMS 1
#else
#define BCL_GRADIENT_TERMS 6
#endif
        float d = view->gradient_delta;
#pragma nounroll
        for (int term = 0; term < BCL_GRADIENT_TERMS; ++term) {
            int axis = term >> 1;
            float off = (term & 1) ? -d : d, sign = (term & 1) ? -1.0f : 1.0f;
            float sx = axis == 0 ? off : 0.0f, sy = axis == 1 ? off : 0.0f,
                  sz = axis == 2 ? off : 0.0f;
            BCL_VECTORIZE
            for (int l = 0; l < BCL_RAYS; ++l) {
                float t = tgs[l];
#ifdef BCL_CURVATURE
                float d[10], k1, k2;
                bcl_value_hessian(BCL_RAY_ARGS, view->eye.x + t * dxs[l],
                                  view->eye.y + t * dys[l], view->eye.z + t * dzs[l], d);
                gs[0][l] = d[1]; gs[1][l] = d[2]; gs[2][l] = d[3];
                bcl_principal_curvatures(d, &k1, &k2);
                BCL_PIECE(_curvatures)(&states, l, k1, k2);
#elif defined(BCL_EXACT_GRADIENT)
                float g[4];
                bcl_value_gradient(BCL_RAY_ARGS, view->eye.x + t * dxs[l],
                                   view->eye.y + t * dys[l], view->eye.z + t * dzs[l], g);
                gs[0][l] = g[1]; gs[1][l] = g[2]; gs[2][l] = g[3];
#else
                float v = BCL_VALUE(view->eye.x + t * dxs[l] + sx, view->eye.y + t * dys[l] + sy,
                                    view->eye.z + t * dzs[l] + sz);
                gs[axis][l] += sign * v;
#endif
            }
        }
#endif
    }

    /* Finish, one pixel at a time. */
    for (int l = 0; l < BCL_RAYS; ++l) {
        if (pixel_of[l] < 0) continue;
        float t_depth = INFINITY;
        bcl_ray ray = {view->eye.x, view->eye.y, view->eye.z, dxs[l], dys[l], dzs[l], t0s[l],
                       t1s[l]};
        float4 color = (float4)(0.0f);
        if (ray.t0 <= ray.t1)
            color = BCL_PIECE(_finish)(&states, l, &ray, gs[0][l], gs[1][l], gs[2][l], nxs[l], nys[l],
                                       nzs[l], &t_depth, BCL_RAY_ARGS);
        rgba[pixel_of[l]] = color;
        depth[pixel_of[l]] = t_depth;
    }
}
