/* bcl: code shared by every program. The host prepends this file, then one storage header
 * (storage_image.h or storage_buffer.h), then one filter, then one skeleton (sample.cl, ...).
 * Build-time defines chosen by the host (bcl/programs.py):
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

/* Unit vector along axis p (0 = x, 1 = y, 2 = z). */
inline int3 bcl_axis(int p) { return (int3)(p == 0, p == 1, p == 2); }
