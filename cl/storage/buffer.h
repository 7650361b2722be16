/* Buffer storage: the volume is a __global array of planes [coset][z][y][x], one after
 * another (BCC: plane 0 = a, plane 1 = b; CC: plane 0 only; FCC: planes 0..3 = c0..c3),
 * and interpolation is written out here. Same
 * semantics as the image path: clamp-to-edge, trilinear weights in full float precision. On
 * CPUs this is much faster than PoCL's software image sampler. Scalar code throughout, so
 * that the skeleton's loop over points vectorizes (common.h).
 * Samples are float, or with BCL_PRECISION_UNORM16 ushort u (the value is BCL_DEQUANT(u),
 * applied once per fetch, after interpolation), or with BCL_PRECISION_HALF half (read with
 * vload_half, which needs no half arithmetic). */
#if defined(BCL_PRECISION_UNORM16)
#define BCL_SAMPLE ushort
#define bcl_load(plane, index) convert_float((plane)[index])
#elif defined(BCL_PRECISION_HALF)
#define BCL_SAMPLE half
#define bcl_load(plane, index) vload_half((index), (plane))
#else
#define BCL_SAMPLE float
#define bcl_load(plane, index) ((plane)[index])
#endif
#define BCL_VOLUME_TYPE __global const BCL_SAMPLE *
/* restrict only on the kernels' own parameter: a helper's restrict parameter, inlined, can
 * leave an llvm.experimental.noalias.scope.decl call, which Oclgrind cannot run */
#define BCL_VOLUME_KERNEL_TYPE __global const BCL_SAMPLE *restrict

inline BCL_VOLUME_TYPE bcl_plane(BCL_VOLUME_TYPE vol, int4 dims, int coset) {
    return vol + (size_t)coset * dims.x * dims.y * dims.z;
}

/* The stored sample (u, before BCL_DEQUANT) at integer (i, j, k), clamped to the plane
 * (clamp-to-edge). */
inline float bcl_texel3(BCL_VOLUME_TYPE plane, int4 dims, int i, int j, int k) {
    i = clamp(i, 0, dims.x - 1);
    j = clamp(j, 0, dims.y - 1);
    k = clamp(k, 0, dims.z - 1);
    return bcl_load(plane, (k * dims.y + j) * dims.x + i);
}

inline float bcl_texel(BCL_VOLUME_TYPE plane, int4 dims, int3 i) {
    return bcl_texel3(plane, dims, i.x, i.y, i.z);
}

/* Trilinear interpolation of the stored samples at (x, y, z) in the plane's own index units;
 * each axis clamped once. */
inline float bcl_trilinear(BCL_VOLUME_TYPE plane, int4 dims, float x, float y, float z) {
    float fx = bcl_floor(x), fy = bcl_floor(y), fz = bcl_floor(z);
    float tx = x - fx, ty = y - fy, tz = z - fz;
    int ix = convert_int(fx), iy = convert_int(fy), iz = convert_int(fz);
    int x0 = clamp(ix, 0, dims.x - 1), x1 = clamp(ix + 1, 0, dims.x - 1);
    int y0 = clamp(iy, 0, dims.y - 1) * dims.x, y1 = clamp(iy + 1, 0, dims.y - 1) * dims.x;
    int z0 = clamp(iz, 0, dims.z - 1) * dims.x * dims.y;
    int z1 = clamp(iz + 1, 0, dims.z - 1) * dims.x * dims.y;
    float c00 = mix(bcl_load(plane, z0 + y0 + x0), bcl_load(plane, z0 + y0 + x1), tx);
    float c10 = mix(bcl_load(plane, z0 + y1 + x0), bcl_load(plane, z0 + y1 + x1), tx);
    float c01 = mix(bcl_load(plane, z1 + y0 + x0), bcl_load(plane, z1 + y0 + x1), tx);
    float c11 = mix(bcl_load(plane, z1 + y1 + x0), bcl_load(plane, z1 + y1 + x1), tx);
    return mix(mix(c00, c10, ty), mix(c01, c11, ty), tz);
}

inline float bcl_edge(BCL_VOLUME_TYPE plane, int4 dims, int3 i, int3 step, float t) {
    return mix(bcl_texel3(plane, dims, i.x, i.y, i.z),
               bcl_texel3(plane, dims, i.x + step.x, i.y + step.y, i.z + step.z), t);
}

/* The coset fetches (common.h): coset s is plane s; a linear fetch at a-index r reads the
 * plane at its own index position r - offset. */
#ifdef BCL_COSETS
inline float bcl_fetch_coset(int s, BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return BCL_DEQUANT(bcl_trilinear(bcl_plane(vol, dims, s), dims, r.x - bcl_coset_x(s),
                                     r.y - bcl_coset_y(s), r.z - bcl_coset_z(s)));
}
inline float bcl_edge_coset(int s, BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    BCL_COUNT();
    return BCL_DEQUANT(bcl_edge(bcl_plane(vol, dims, s), dims, i, step, t));
}
inline float bcl_fetch_coset_nearest(int s, BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    return BCL_DEQUANT(bcl_texel(bcl_plane(vol, dims, s), dims, i));
}
#endif
