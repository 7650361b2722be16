/* bcl: code shared by every program. The host prepends this file, then one storage header
 * (storage/image.h or storage/buffer.h), then one filter, then generated structs, then one
 * skeleton (sample.cl, render/raycast.cl). Build-time defines chosen by the host
 * (bcl/kernels/programs.py):
 *   BCL_FILTER=<function>      the filter the skeleton calls
 *   BCL_STORAGE_IMAGE | BCL_STORAGE_BUFFER
 *   BCL_LAYOUT_RG | BCL_LAYOUT_INTERLEAVED | BCL_LAYOUT_CC   (image storage only)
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

/* Every filter has the signature  float name(BCL_VOLUME_PARAMS, float3 r). */
#define BCL_VOLUME_PARAMS BCL_VOLUME_TYPE vol, int4 dims BCL_COUNTER_PARAM
#define BCL_VOLUME_ARGS vol, dims BCL_COUNTER_ARG

/* The paper's removable-singularity guard: A / B, or 0 where B == 0 (then A == 0 too). */
inline float bcl_div(float a, float b) { return b != 0.0f ? a / b : 0.0f; }

/* Median of three without branches; exact (no a + b + c - max - min rounding). */
inline float bcl_median3(float a, float b, float c) {
    return fmax(fmin(a, b), fmin(fmax(a, b), c));
}

/* |v| sorted, largest first (exact, as bcl_median3). */
inline float3 bcl_sorted_abs(float3 v) {
    float3 a = fabs(v);
    return (float3)(fmax(a.x, fmax(a.y, a.z)), bcl_median3(a.x, a.y, a.z),
                    fmin(a.x, fmin(a.y, a.z)));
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
 * samples instead of 8 where a filter knows its point lies on a lattice edge. */

/* The tetrahedron of the linear box spline around r (a-index units), shared by both box
 * filters: base = round(r) (an a point), sign the direction of r - base per axis (never 0),
 * p1 / p3 the axes of the largest / smallest |r - base| (a permutation even on ties: max to
 * the lowest axis, min to the highest), x >= y >= z the sorted |r - base|. The vertices are
 * r1 = base, r2 = base + sign_p1 e_p1 (both a), and in b-index units r4 = base + min(sign, 0),
 * r3 = r4 - sign_p3 e_p3; their barycentric weights 1-x-y, x-y, y-z, y+z (Section 4.3). */
typedef struct {
    int3 base, sign;
    int p1, p3;
    float x, y, z;
} bcl_tetrahedron;

inline bcl_tetrahedron bcl_tetrahedron_at(float3 r) {
    bcl_tetrahedron t;
    float3 base = round(r);
    float3 d = r - base;
    float3 a = fabs(d);
    t.base = convert_int3(base);
    t.sign = select((int3)(1), (int3)(-1), d < 0.0f);
    t.p1 = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    t.p3 = (a.z <= a.y && a.z <= a.x) ? 2 : (a.y <= a.x ? 1 : 0);
    t.x = fmax(a.x, fmax(a.y, a.z));
    t.z = fmin(a.x, fmin(a.y, a.z));
    t.y = bcl_median3(a.x, a.y, a.z);
    return t;
}
