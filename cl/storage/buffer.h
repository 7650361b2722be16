/* Buffer storage: the volume is a __global float array of planes [lattice][z][y][x]
 * (plane 0 = a, plane 1 = b; a CC volume has only plane 0), and interpolation is written out
 * here. Same semantics as the image path: clamp-to-edge, trilinear weights in full float
 * precision. On CPUs this is much faster than PoCL's software image sampler. Scalar code
 * throughout, so that the skeleton's loop over points vectorizes (common.h). */
#define BCL_VOLUME_TYPE __global const float *
/* restrict only on the kernels' own parameter: a helper's restrict parameter, inlined, can
 * leave an llvm.experimental.noalias.scope.decl call, which Oclgrind cannot run */
#define BCL_VOLUME_KERNEL_TYPE __global const float *restrict

inline __global const float *bcl_plane(BCL_VOLUME_TYPE vol, int4 dims, int lattice) {
    return vol + (size_t)lattice * dims.x * dims.y * dims.z;
}

/* The sample at integer (i, j, k), clamped to the plane (clamp-to-edge). */
inline float bcl_texel3(__global const float *plane, int4 dims, int i, int j, int k) {
    i = clamp(i, 0, dims.x - 1);
    j = clamp(j, 0, dims.y - 1);
    k = clamp(k, 0, dims.z - 1);
    return plane[(k * dims.y + j) * dims.x + i];
}

inline float bcl_texel(__global const float *plane, int4 dims, int3 i) {
    return bcl_texel3(plane, dims, i.x, i.y, i.z);
}

/* Trilinear interpolation at (x, y, z) in the plane's own index units; each axis clamped once. */
inline float bcl_trilinear(__global const float *plane, int4 dims, float x, float y, float z) {
    float fx = bcl_floor(x), fy = bcl_floor(y), fz = bcl_floor(z);
    float tx = x - fx, ty = y - fy, tz = z - fz;
    int ix = convert_int(fx), iy = convert_int(fy), iz = convert_int(fz);
    int x0 = clamp(ix, 0, dims.x - 1), x1 = clamp(ix + 1, 0, dims.x - 1);
    int y0 = clamp(iy, 0, dims.y - 1) * dims.x, y1 = clamp(iy + 1, 0, dims.y - 1) * dims.x;
    int z0 = clamp(iz, 0, dims.z - 1) * dims.x * dims.y;
    int z1 = clamp(iz + 1, 0, dims.z - 1) * dims.x * dims.y;
    float c00 = mix(plane[z0 + y0 + x0], plane[z0 + y0 + x1], tx);
    float c10 = mix(plane[z0 + y1 + x0], plane[z0 + y1 + x1], tx);
    float c01 = mix(plane[z1 + y0 + x0], plane[z1 + y0 + x1], tx);
    float c11 = mix(plane[z1 + y1 + x0], plane[z1 + y1 + x1], tx);
    return mix(mix(c00, c10, ty), mix(c01, c11, ty), tz);
}

inline float bcl_fetch_a(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(bcl_plane(vol, dims, 0), dims, r.x, r.y, r.z);
}
inline float bcl_fetch_b(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(bcl_plane(vol, dims, 1), dims, r.x - 0.5f, r.y - 0.5f, r.z - 0.5f);
}
inline float bcl_edge(__global const float *plane, int4 dims, int3 i, int3 step, float t) {
    return mix(bcl_texel3(plane, dims, i.x, i.y, i.z),
               bcl_texel3(plane, dims, i.x + step.x, i.y + step.y, i.z + step.z), t);
}
inline float bcl_edge_a(BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    BCL_COUNT();
    return bcl_edge(bcl_plane(vol, dims, 0), dims, i, step, t);
}
inline float bcl_edge_b(BCL_VOLUME_PARAMS, int3 i, int3 step, float t) {
    BCL_COUNT();
    return bcl_edge(bcl_plane(vol, dims, 1), dims, i, step, t);
}
inline float bcl_fetch_a_nearest(BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    return bcl_texel(bcl_plane(vol, dims, 0), dims, i);
}
inline float bcl_fetch_b_nearest(BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    return bcl_texel(bcl_plane(vol, dims, 1), dims, i);
}
