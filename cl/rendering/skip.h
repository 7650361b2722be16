/* Empty-space skipping (BCL_SKIP), per lane in the march's vectorized loops: a ray looks at
 * the block grid (bcl/rendering/blocks.py) where its next sample k enters a new block or
 * cube (raycast.cl, bcl_look: a loop of its own, run only in rounds where some lane needs
 * it) and, where a cube of blocks around that block cannot matter to its mode, jumps the
 * samples inside the cube; then it takes its next sample as usual, in the same round. No
 * scalar code runs between rounds: the look is selects, which the vector loop if-converts.
 *
 * The cube: for a piece whose block test does not read the ray's state (`_skip_static`:
 * iso's `hi >= iso`, dvr's transparency), the host evaluates the piece's own `_matters` over
 * every block (raycast.cl, bcl_block_matters) and makes from it, per settings, a signed
 * distance field (blocks.distance_field): for a block that cannot matter, d > 0, its
 * Chebyshev (chessboard) distance in blocks to the nearest block that can, so every block
 * within d - 1 of it cannot matter: the ray jumps the cube of radius d - 1 around it
 * (clamped to the grid); for a block that matters, -e, e its distance to the nearest block
 * that cannot, so every block within e - 1 of it matters: the ray marches to that cube's
 * exit without looking again. For a piece whose test reads the state (mip's `hi > max so
 * far`), the cube is the lane's own block, tested with the lane's state.
 *
 * Safety: a jumped sample must lie, however float32 rounds its position (by a few times
 * 2^-12 a-cells for positions, eye included, within 2^12 cells of the origin: the margin
 * below covers that; a camera much further away is outside what it covers), in a block
 * of the cube, whose blocks' ranges then bound its value. So the jump takes only the samples
 * whose distances lie in [from, to]: past every face the ray enters the cube by, moved in
 * by BCL_SKIP_MARGIN a-cells (in t: `margin` per axis), and before every face it leaves by,
 * moved in likewise. On an axis the ray runs parallel to, the cube's slab holds the whole
 * ray or none of it: the ray's offset there must lie the margin inside the slab. The cube
 * is a box, so a sample inside all its slabs by the margin is in it. The samples it takes
 * are the very ones it takes without skipping (the same equidistant sequence); a ray whose
 * sample k is not past `from` (near the cube's entry faces) takes it and looks again once
 * past `from`. A piece that pairs (pre-integrated dvr: the segment into a sample reads the
 * one before) keeps the segment into the cube and lands on the cube's last sample, taken
 * only as the front of the next segment: every segment it passes runs between two samples
 * of the cube (a box: the segment stays in it), and each value between the two is taken
 * somewhere along the segment (every filter of bcl is continuous: box-nearest too, the
 * linear box spline from nearest fetches), so lies in the range of a block of the cube;
 * the mode's test (tf.h: widened to whole cells of the pre-integrated table) found each of
 * those blocks' ranges transparent, so the segment's pre-integrated opacity is 0. Centred on the ray's block, a cube of radius r takes the ray at least r
 * blocks further along each axis it crosses.
 *
 * blocks[(bz * nby + by) * nbx + bx] holds (min, max) for block (bx, by, bz), dist[...] the
 * distance; view->block_cells.xyz is a block's side in a-cells along x, y, z (fewer along a
 * thick-slice axis: blocks.py, block_cells_for), view->block_count.xyz = (nbx, nby, nbz).
 * Positions q are in block units:
 * q = ((eye + t dir - origin) * inv_spacing - index_offset) / cells. */

#define BCL_SKIP_MARGIN (1.0f / 64.0f)

/* The eye in block units (q = q_eye + t q_dir: the same for every ray), outside the vector
 * loops (in them, only scalars: cl/common.h). */
inline float3 bcl_skip_q_eye(__constant bcl_view *view) {
    return ((view->eye.xyz - view->origin.xyz) * view->inv_spacing.xyz -
            view->index_offset.xyz) / view->block_cells.xyz;   /* in the uploaded grid */
}

/* Along one axis (last: the last block): the block the position q falls in, clamped to the
 * grid. */
inline float bcl_skip_block(float q, float last) {
    return clamp(floor(q), 0.0f, last);
}

/* Along one axis: the distances along the ray at which it enters (*t_in) and leaves
 * (*t_out) the slab of the blocks within `radius` of `block` (clamped to the grid), each
 * moved into it by the margin m (in block units), and where it leaves it (*t_exit); *out: a
 * ray parallel to the axis that is not inside it by the margin (q_inv = 1 / q_dir, 0 there). */
inline void bcl_skip_slab(float block, float radius, float last, float q_eye, float q_dir,
                          float q_inv, float m, float *t_in, float *t_out, float *t_exit,
                          int *out) {
    float lo = fmax(block - radius, 0.0f), hi = fmin(block + radius, last) + 1.0f;
    int rising = q_dir > 0.0f, parallel = q_dir == 0.0f;
    float mt = (q_inv < 0.0f ? -q_inv : q_inv) * m;
    float far = ((rising ? hi : lo) - q_eye) * q_inv;
    *t_in = parallel ? -INFINITY : ((rising ? lo : hi) - q_eye) * q_inv + mt;
    *t_out = parallel ? INFINITY : far - mt;
    *t_exit = parallel ? INFINITY : far;
    *out = parallel & ((q_eye < lo + m) | (q_eye > hi - m));
}

/* The cube of `radius` blocks around block (bx, by, bz) (clamped to the grid) along the ray
 * q = q_eye + t q_dir (per axis): the distances [*from, *to] whose samples lie in it however
 * their positions round (none: *from > *to), and where the ray leaves it (*exit). */
inline void bcl_skip_cube(__constant bcl_view *view, float bx, float by, float bz, float radius,
                          float ex, float ey, float ez, float qx, float qy, float qz, float ix,
                          float iy, float iz, float *from, float *to, float *exit) {
    float ax, bx_, cx, ay, by_, cy, az, bz_, cz;
    int ox, oy, oz;
    bcl_skip_slab(bx, radius, view->block_count.x - 1.0f, ex, qx, ix,
                  BCL_SKIP_MARGIN / view->block_cells.x, &ax, &bx_, &cx, &ox);
    bcl_skip_slab(by, radius, view->block_count.y - 1.0f, ey, qy, iy,
                  BCL_SKIP_MARGIN / view->block_cells.y, &ay, &by_, &cy, &oy);
    bcl_skip_slab(bz, radius, view->block_count.z - 1.0f, ez, qz, iz,
                  BCL_SKIP_MARGIN / view->block_cells.z, &az, &bz_, &cz, &oz);
    *from = fmax(fmax(ax, ay), az);
    *to = (ox | oy | oz) ? -INFINITY : fmin(fmin(bx_, by_), bz_);
    *exit = fmin(fmin(cx, cy), cz);
}

/* The last of samples 1..n (bcl_sample_t) at or before t, 0 if none. */
inline int bcl_last_sample_before(float t, float t0, float t1, float inv_step, int n) {
    return t >= t1 ? n : (int)clamp(floor((t - t0) * inv_step), 0.0f, (float)(n - 1));
}

/* The first of samples 1..n at or after t, n + 1 if none. */
inline int bcl_first_sample_after(float t, float t0, float t1, float inv_step, int n) {
    return t > t1 ? n + 1 : (int)clamp(ceil((t - t0) * inv_step), 1.0f, (float)n);
}
