/* bcl: code shared by every program. The host prepends this file, then one storage header
 * (storage/image.h or storage/buffer.h), then one filter, then generated structs, then one
 * skeleton (sample.cl, render/raycast.cl). Build-time defines chosen by the host
 * (bcl/kernels/programs.py):
 *   BCL_FILTER=<name>          the filter: cl/filters/<name>.cl, bcl_<name>_index (api.h)
 *   BCL_STORAGE_IMAGE | BCL_STORAGE_BUFFER
 *   BCL_LAYOUT_RG | BCL_LAYOUT_INTERLEAVED | BCL_LAYOUT_CC   (image storage only)
 *   BCL_PRECISION_UNORM16 | BCL_PRECISION_HALF   16-bit samples (float32 without either)
 *   BCL_COUNT_FETCHES          count texture lookups per evaluation
 */

/* Positions handed to filters are in a-index units: a[k][j][i] sits at (i, j, k), b[k][j][i]
 * at (i + 1/2, j + 1/2, k + 1/2). */

#ifdef BCL_COUNT_FETCHES
#define BCL_COUNTER_PARAM , int *bcl_nfetch
#define BCL_COUNTER_ARG , bcl_nfetch
#define BCL_COUNT() (*bcl_nfetch += 1)
#else
#define BCL_COUNTER_PARAM
#define BCL_COUNTER_ARG
#define BCL_COUNT() ((void)0)
#endif

/* 16-bit unorm samples stand for quant.x + quant.y * u (a per-volume offset and scale, a
 * kernel argument): the storage header applies it to each fetch's interpolated u, which is
 * exact in real arithmetic since interpolation weights sum to one. Other precisions store
 * the values themselves and take no such argument. */
#ifdef BCL_PRECISION_UNORM16
#define BCL_QUANT_PARAM , float2 quant
#define BCL_QUANT_ARG , quant
#define BCL_DEQUANT(u) (quant.x + quant.y * (u))
#else
#define BCL_QUANT_PARAM
#define BCL_QUANT_ARG
#define BCL_DEQUANT(u) (u)
#endif

/* Every filter has the signature  float bcl_<name>_index(BCL_VOLUME_PARAMS, float3 r); a skeleton's
 * kernel takes the volume as BCL_VOLUME_KERNEL_PARAMS (the host passes DeviceVolume.args). */
#define BCL_VOLUME_PARAMS BCL_VOLUME_TYPE vol, int4 dims BCL_QUANT_PARAM BCL_COUNTER_PARAM
#define BCL_VOLUME_ARGS vol, dims BCL_QUANT_ARG BCL_COUNTER_ARG
#define BCL_VOLUME_KERNEL_PARAMS BCL_VOLUME_KERNEL_TYPE vol, int4 dims BCL_QUANT_PARAM

/* Code style for CPU vectorization. On CPUs, PoCL turns the skeleton's loop over points into
 * SIMD code (one point per lane) with LLVM's loop vectorizer, which gives up on a loop that
 * holds a single vector-typed value: a float3 / int3 operator (v - 0.5f, i + step), a vector
 * built-in (floor(v), clamp(v, ..), fabs(v); PoCL's own are x86 vector intrinsics), or a call
 * left un-inlined. So every program's code is inlined (below), and kernels compute in
 * scalars: a vector is only built from components, (float3)(x, y, z), and read by component,
 * r.x, which the compiler folds away. tests/kernels/test_vectorize.py checks every filter. */
#ifdef __clang__
/* popped by the skeleton in bcl's programs, at the end of bcl.h in a user's */
#pragma clang attribute push (__attribute__((always_inline)), apply_to = function)
/* The loop pragma asks for a width the first compile stage cannot honour (PoCL vectorizes
 * later, when it builds the work-group function): keep that stage's warning out of the log. */
#pragma clang diagnostic ignored "-Wpass-failed"
#endif

/* The pragma before the skeleton's loop over points: SIMD width BCL_SIMD_WIDTH (set by the
 * host on CPUs, bcl.Device.simd_width), one vector per iteration. */
#define BCL_PRAGMA(x) _Pragma(#x)
#if defined(__clang__) && defined(BCL_SIMD_WIDTH)
#define BCL_VECTORIZE_WIDTH(w) BCL_PRAGMA(clang loop vectorize_width(w) interleave_count(1))
#define BCL_VECTORIZE BCL_VECTORIZE_WIDTH(BCL_SIMD_WIDTH)
#else
#define BCL_VECTORIZE
#endif

/* The paper's removable-singularity guard: A / B, or 0 where B == 0 (then A == 0 too). */
inline float bcl_div(float a, float b) { return b != 0.0f ? a / b : 0.0f; }

/* Max / min of numbers that are never NaN, as one compare and select each (fmax / fmin also
 * handle NaN, which costs two more vector instructions each on PoCL). */
inline float bcl_max(float a, float b) { return a > b ? a : b; }
inline float bcl_min(float a, float b) { return a < b ? a : b; }

/* Median of three without branches; exact (no a + b + c - max - min rounding). */
inline float bcl_median3(float a, float b, float c) {
    return bcl_max(bcl_min(a, b), bcl_min(bcl_max(a, b), c));
}

/* A position (index units) bounded to +-2^20: far outside the volume the value no longer
 * changes in a useful way, and the bound keeps integer conversions defined. */
inline float bcl_clamp_position(float x) { return bcl_min(bcl_max(x, -1048576.0f), 1048576.0f); }

/* floor(x) for |x| < 2^31 (positions are bounded to 2^20, bcl_clamp_position): truncate,
 * then step down where truncation went up. Exact; 4 SIMD instructions, where PoCL's floor()
 * also handles NaN, infinities and huge values in about 15. */
inline float bcl_floor(float x) {
    float t = convert_float(convert_int(x));
    return t > x ? t - 1.0f : t;
}

/* r rounded to the nearest integer, halves up, and *d = r - that, exactly, in [-1/2, 1/2).
 * floor and a compare: round() (halves away from zero) has no SIMD instruction and costs
 * about ten. Where the two differ (d = -1/2 or 1/2) the box spline is continuous. */
inline float bcl_round(float r, float *d) {
    float f = bcl_floor(r), t = r - f;
    float up = t >= 0.5f ? 1.0f : 0.0f;
    *d = t - up;
    return f + up;
}

/* Unit vector along axis p (0 = x, 1 = y, 2 = z). */
inline int3 bcl_axis(int p) { return (int3)(p == 0, p == 1, p == 2); }

/* Fetch primitives every storage header provides (positions in a-index units for the linear
 * fetches, in each sub-lattice's own index units for the others; each counts as one lookup):
 *   bcl_fetch_a(V, float3 r), bcl_fetch_b(V, float3 r)   trilinear fetch at r
 *   bcl_edge_a(V, int3 i, int3 step, float t)           linear fetch at i + t step, on the
 *   bcl_edge_b(V, int3 i, int3 step, float t)           edge from i to i + step (t in [0, 1])
 *   bcl_fetch_a_nearest(V, int3 i), bcl_fetch_b_nearest(V, int3 i)
 * The edge fetch is the same texture read as bcl_fetch_*; the buffer path uses it to read 2
 * samples instead of 8 where a filter knows its point lies on a lattice edge.
 * They are the BCC names (a = coset 0, b = coset 1; CC has only a) of the coset fetches
 * below, which every storage header provides for every lattice. */

/* The lattice's cosets, generated by the host from its descriptor (bcl.LATTICES, through
 * Lattice.c_defines): BCL_COSETS cosets, coset s's sample [k][j][i] at a-index position
 * (i, j, k) + (bcl_coset_x(s), bcl_coset_y(s), bcl_coset_z(s)), so a trilinear fetch of
 * coset s at a-index r reads its own index position r - offset. A program that reads no
 * volume (an analytic signal) has no table and no fetches. The fetches over a coset index:
 *   bcl_fetch_coset(int s, V, float3 r)                  trilinear fetch at r (a-index)
 *   bcl_edge_coset(int s, V, int3 i, int3 step, float t) linear fetch on the edge from i to
 *                                                        i + step, in coset s's own index
 *   bcl_fetch_coset_nearest(int s, V, int3 i)            sample i of coset s
 * (buffers provide all three; images the first two in the RG, RGBA and CC layouts, the
 * nearest one in the interleaved layout). The coset index comes first so that the BCC names
 * are thin definitions over them. */
#ifdef BCL_COSETS
__constant float bcl_coset_offsets[3 * BCL_COSETS] = {BCL_COSET_OFFSETS};
inline float bcl_coset_x(int s) { return bcl_coset_offsets[3 * s]; }
inline float bcl_coset_y(int s) { return bcl_coset_offsets[3 * s + 1]; }
inline float bcl_coset_z(int s) { return bcl_coset_offsets[3 * s + 2]; }
#endif
#define bcl_fetch_a(...) bcl_fetch_coset(0, __VA_ARGS__)
#define bcl_fetch_b(...) bcl_fetch_coset(1, __VA_ARGS__)
#define bcl_edge_a(...) bcl_edge_coset(0, __VA_ARGS__)
#define bcl_edge_b(...) bcl_edge_coset(1, __VA_ARGS__)
#define bcl_fetch_a_nearest(...) bcl_fetch_coset_nearest(0, __VA_ARGS__)
#define bcl_fetch_b_nearest(...) bcl_fetch_coset_nearest(1, __VA_ARGS__)

/* The tetrahedron of the linear box spline around r (a-index units), shared by both box
 * filters: base = round(r) (an a point), sign the direction of r - base per axis (never 0),
 * p1 / p3 the axes of the largest / smallest |r - base| (a permutation even on ties: max to
 * the lowest axis, min to the highest), x >= y >= z the sorted |r - base|. The vertices are
 * r1 = base, r2 = r1 + step_a (both a; step_a = sign_p1 e_p1), and in b-index units
 * r4 = base + min(sign, 0), r3 = r4 + step_b (step_b = -sign_p3 e_p3); their barycentric
 * weights 1-x-y, x-y, y-z, y+z (Section 4.3). */
typedef struct {
    int3 r1, r2, step_a;   /* a-index */
    int3 r4, r3, step_b;   /* b-index */
    float x, y, z;
} bcl_tetrahedron;

inline bcl_tetrahedron bcl_tetrahedron_at(float3 r) {
    bcl_tetrahedron t;
    float dx, dy, dz;
    float bx = bcl_round(r.x, &dx), by = bcl_round(r.y, &dy), bz = bcl_round(r.z, &dz);
    float ax = fabs(dx), ay = fabs(dy), az = fabs(dz);
    int sx = dx < 0.0f ? -1 : 1, sy = dy < 0.0f ? -1 : 1, sz = dz < 0.0f ? -1 : 1;
    /* which axis is p1 (max, the lowest axis on ties) and p3 (min, the highest on ties) */
    int e1x = (ax >= ay) & (ax >= az), e1y = !e1x & (ay >= az), e1z = !e1x & !e1y;
    int e3z = (az <= ay) & (az <= ax), e3y = !e3z & (ay <= ax), e3x = !e3z & !e3y;
    int ix = convert_int(bx), iy = convert_int(by), iz = convert_int(bz);
    int jx = dx < 0.0f ? ix - 1 : ix, jy = dy < 0.0f ? iy - 1 : iy, jz = dz < 0.0f ? iz - 1 : iz;
    int ux = e1x ? sx : 0, uy = e1y ? sy : 0, uz = e1z ? sz : 0;      /* step_a */
    int vx = e3x ? -sx : 0, vy = e3y ? -sy : 0, vz = e3z ? -sz : 0;   /* step_b */
    t.r1 = (int3)(ix, iy, iz);
    t.step_a = (int3)(ux, uy, uz);
    t.r2 = (int3)(ix + ux, iy + uy, iz + uz);
    t.r4 = (int3)(jx, jy, jz);
    t.step_b = (int3)(vx, vy, vz);
    t.r3 = (int3)(jx + vx, jy + vy, jz + vz);
    t.x = bcl_max(ax, bcl_max(ay, az));
    t.z = bcl_min(ax, bcl_min(ay, az));
    t.y = bcl_median3(ax, ay, az);
    return t;
}

/* The signed axis of the middle |r - base| (neither step_a's nor step_b's axis), one component:
 * the sign of r - base there is 1 + 2 (r4 - r1) (r4 = base + min(sign, 0)). */
inline int bcl_tetrahedron_middle(int r1, int r4, int step_a, int step_b) {
    return (1 + 2 * (r4 - r1)) * (1 - step_a * step_a - step_b * step_b);
}

/* Value and gradient (a-index units) of the linear box spline on tetrahedron t from its
 * vertices' samples s1..s4: f = s1 + x (s2 - s1) + y (s3 + s4 - s1 - s2) + z (s4 - s3) with
 * x, y, z the sorted |r - base| along the signed axes step_a, the middle one and -step_b, so
 * the gradient is constant on the tetrahedron. d[0] value, d[1..3] d/dx, d/dy, d/dz. */
inline void bcl_tetrahedron_gradient(bcl_tetrahedron t, float s1, float s2, float s3, float s4,
                                     float *d) {
    float gx = s2 - s1, gy = s3 + s4 - s1 - s2, gz = s4 - s3;
    d[0] = s1 + t.x * gx + t.y * gy + t.z * gz;
    d[1] = gx * t.step_a.x + gy * bcl_tetrahedron_middle(t.r1.x, t.r4.x, t.step_a.x, t.step_b.x)
         - gz * t.step_b.x;
    d[2] = gx * t.step_a.y + gy * bcl_tetrahedron_middle(t.r1.y, t.r4.y, t.step_a.y, t.step_b.y)
         - gz * t.step_b.y;
    d[3] = gx * t.step_a.z + gy * bcl_tetrahedron_middle(t.r1.z, t.r4.z, t.step_a.z, t.step_b.z)
         - gz * t.step_b.z;
}
