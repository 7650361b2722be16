/* Empty-space skipping (BCL_SKIP): the ray walks the block grid (bcl/rendering/blocks.py)
 * block by block (Amanatides & Woo) and jumps the samples inside runs of consecutive blocks
 * that cannot matter to its mode; it crosses cubes of blocks that cannot matter, or that all
 * matter, in one step.
 *
 * Safety: a jumped sample must lie, however float32 rounds its position (by a few times
 * 2^-12 a-cells for positions, eye included, within 2^12 cells of the origin), in a block
 * of the run, whose range then bounds its value. So it keeps BCL_SKIP_MARGIN a-cells (in t:
 * `margin` per axis) from every face of the run's blocks that leads out of the run: a run
 * joins two blocks only across a clean crossing (no other axis crossed within its margin,
 * so the ray passes no edge there), and jumps only the samples between the first block's
 * faces and the last block's faces moved in by the margin. The samples it takes are the
 * very ones it takes without skipping (the same equidistant sequence).
 *
 * blocks[(bz * nby + by) * nbx + bx] holds (min, max) for block (bx, by, bz);
 * view->block_cells.xyz is a block's side in a-cells along x, y, z (fewer along a
 * thick-slice axis: blocks.py, block_cells_for), view->block_count.xyz = (nbx, nby, nbz).
 * Positions q are in block units:
 * q = ((eye + t dir - origin) * inv_spacing - index_offset) / cells.
 *
 * Cubes follow the blocks: level i (1..BCL_SKIP_LEVELS) at i * nb + the block's index (nb
 * blocks in all) holds (min, max) over the blocks within radius bcl_walk_radius(i) of it per
 * axis (clamped to the grid), the union of their ranges; at (BCL_SKIP_LEVELS + i) * nb + the
 * index, (max of the mins, min of the maxes), the part every one of their ranges holds. A ray
 * in a block whose cube cannot matter leaves that whole cube at once (bcl_walk_leave_box),
 * instead of stepping through its blocks one by one: the walk's steps are scalar code, and
 * on a fine grid they cost more than the samples saved. Likewise where the common part
 * matters (so every block of the cube does: a mode's test that a range matters holds for
 * any range around it) it marches the whole cube without testing its blocks; marching a
 * sample is always safe.
 * The cube is a box, so a sample at least the margin inside it lies in it however its
 * position rounds; the walk then starts again in the block after it. Centred on the ray's
 * block, a cube takes the ray at least its radius of blocks further along each axis it
 * crosses, wherever the ray is in the block (an aligned coarse block ends at once where the
 * ray enters it near its far side). */

#define BCL_SKIP_MARGIN (1.0f / 64.0f)
#define BCL_SKIP_LEVELS 4   /* cubes of radius 1, 2, 4, 8 (bcl/rendering/blocks.py: RADII) */

typedef struct {
    float3 block;            /* the current block (whole numbers) */
    float3 t_last, t_next;   /* where the ray crosses its slab faces, entering and leaving */
    float3 q_inv, c_next;    /* t_next = block * q_inv + c_next (q_inv 0 on parallel axes) */
    float3 c_last;           /* t_last = block * q_inv + c_last */
    float3 q_eye, q_dir;     /* the ray in block units: q = q_eye + t q_dir */
    float3 margin;           /* BCL_SKIP_MARGIN in t along each axis (0 on parallel axes) */
    float3 up, last;         /* +1 or -1: the way the ray goes per axis; the last block */
    int3 stride;             /* what a step along each axis adds to the index */
    int index;               /* the current block's index in the grid */
    int count;               /* the blocks in the grid: the cubes' levels' stride */
    bool inside;             /* the current block is in the grid */
    bool jumps;              /* no parallel axis runs within the margin of a face */
} bcl_walk;

inline bcl_walk bcl_walk_start(__constant bcl_view *view, float3 eye, float3 dir, float t0) {
    bcl_walk w;
    float3 cells = view->block_cells.xyz, m = BCL_SKIP_MARGIN / cells;   /* m per axis */
    float3 q_dir = dir * view->inv_spacing.xyz / cells;
    float3 q_eye = ((eye - view->origin.xyz) * view->inv_spacing.xyz - view->index_offset.xyz) /
                   cells;   /* in the uploaded samples' grid (a brick's own) */
    int3 parallel = q_dir == 0.0f, rising = q_dir > 0.0f;
    w.last = view->block_count.xyz - 1.0f;
    w.block = clamp(floor(q_eye + t0 * q_dir), (float3)(0.0f), w.last);
    w.up = select((float3)(-1.0f), (float3)(1.0f), rising);
    w.q_inv = select(1.0f / q_dir, (float3)(0.0f), parallel);
    /* the faces a block's slab is entered and left by: block + (0 or 1) */
    float3 enter = select((float3)(1.0f), (float3)(0.0f), rising);
    float3 c_last = select((enter - q_eye) * w.q_inv, (float3)(-INFINITY), parallel);
    w.c_next = select((1.0f - enter - q_eye) * w.q_inv, (float3)(INFINITY), parallel);
    w.c_last = c_last;
    w.q_eye = q_eye;
    w.q_dir = q_dir;
    w.t_last = w.block * w.q_inv + c_last;
    w.t_next = w.block * w.q_inv + w.c_next;
    w.margin = fabs(w.q_inv) * m;
    int3 n = convert_int3(view->block_count.xyz);
    w.stride = (int3)(1, n.x, n.x * n.y) * select((int3)(-1), (int3)(1), rising);
    int3 b = convert_int3(w.block);
    w.index = (b.z * n.y + b.y) * n.x + b.x;
    w.count = n.x * n.y * n.z;
    float3 f = q_eye - floor(q_eye);   /* where a parallel axis sits in its block */
    w.jumps = !any(parallel & ((f < m) | (f > 1.0f - m)));
    w.inside = true;
    return w;
}

/* Where the ray leaves the current block. */
inline float bcl_walk_exit(const bcl_walk *w) {
    return fmin(fmin(w->t_next.x, w->t_next.y), w->t_next.z);
}

/* The part of the current block a jump may cover: its faces moved in by the margin. */
inline float bcl_walk_from(const bcl_walk *w) {
    float3 t = w->t_last + w->margin;
    return fmax(fmax(t.x, t.y), t.z);
}
inline float bcl_walk_to(const bcl_walk *w) {
    float3 t = w->t_next - w->margin;
    return fmin(fmin(t.x, t.y), t.z);
}

/* On to the next block, across the face the ray leaves the current one by; *clean tells
 * whether the crossing is clean (every other axis's faces at least their margin away in t),
 * where the caller asks (a run of blocks that cannot matter). */
inline void bcl_walk_step(bcl_walk *w, bool *clean) {
    float3 t = w->t_next;
    float tc = fmin(fmin(t.x, t.y), t.z);
    int axis = t.x == tc ? 0 : (t.y == tc ? 1 : 2);
    int3 e = bcl_axis(axis) != 0;
    if (clean) *clean = all(((tc - w->t_last >= w->margin) & (t - tc >= w->margin)) | e);
    w->block = select(w->block, w->block + w->up, e);
    w->t_last = select(w->t_last, t, e);
    w->t_next = select(t, w->block * w->q_inv + w->c_next, e);
    w->index += axis == 0 ? w->stride.x : (axis == 1 ? w->stride.y : w->stride.z);
    float b = axis == 0 ? w->block.x : (axis == 1 ? w->block.y : w->block.z);
    float last = axis == 0 ? w->last.x : (axis == 1 ? w->last.y : w->last.z);
    w->inside = b >= 0.0f && b <= last;   /* only the stepped axis can leave the grid */
}

inline void bcl_walk_next(bcl_walk *w) { bcl_walk_step(w, 0); }

/* Cube level i's radius in blocks: 1, 2, 4, 8. */
inline float bcl_walk_radius(int level) { return (float)(1 << (level - 1)); }

/* Past the cube of blocks within `radius` of the current block (clamped to the grid):
 * returns where a jump through it ends (its exit faces moved in by the margin; *t_exit: the
 * exit itself) and starts
 * the walk again in the block the ray enters next (on the exit axis the one beyond, on the
 * others where its position falls, within the cube: rounding near an edge can only add a
 * block to visit, as at the start). *clean tells whether the crossing is clean: the exit
 * point at least the margin inside the new block's slabs on the other axes (so a run may go
 * on into it). */
inline float bcl_walk_leave_box(bcl_walk *w, float radius, bool *clean, float *t_exit) {
    float3 lo = fmax(w->block - radius, 0.0f);
    float3 hi = fmin(w->block + radius, w->last);
    float3 far = select(lo, hi, w->up > 0.0f);
    float3 t = far * w->q_inv + w->c_next;   /* the exit faces (INFINITY on parallel axes) */
    float3 to = t - w->margin;
    float tc = fmin(fmin(t.x, t.y), t.z);
    int3 e = bcl_axis(t.x == tc ? 0 : (t.y == tc ? 1 : 2)) != 0;
    float3 b = select(clamp(floor(w->q_eye + tc * w->q_dir), lo, hi), far + w->up, e);
    w->block = b;
    w->t_last = b * w->q_inv + w->c_last;
    w->t_next = b * w->q_inv + w->c_next;
    int3 i = convert_int3(b), stride = convert_int3(abs(w->stride));
    w->index = i.x * stride.x + i.y * stride.y + i.z * stride.z;
    w->inside = all((b >= 0.0f) & (b <= w->last));
    *clean = all(((tc - w->t_last >= w->margin) & (w->t_next - tc >= w->margin)) | e);
    *t_exit = tc;
    return fmin(fmin(to.x, to.y), to.z);
}

inline bool bcl_walk_next_clean(bcl_walk *w) {
    bool clean;
    bcl_walk_step(w, &clean);
    return clean;
}

/* The last of samples 1..n (bcl_sample_t) at or before t, 0 if none. */
inline int bcl_last_sample_before(float t, float t0, float t1, float inv_step, int n) {
    return t >= t1 ? n : (int)clamp(floor((t - t0) * inv_step), 0.0f, (float)(n - 1));
}

/* The first of samples 1..n at or after t, n + 1 if none. */
inline int bcl_first_sample_after(float t, float t0, float t1, float inv_step, int n) {
    return t > t1 ? n + 1 : (int)clamp(ceil((t - t0) * inv_step), 1.0f, (float)n);
}
