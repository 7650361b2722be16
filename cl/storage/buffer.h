/* Buffer storage: the volume is a __global float array of planes [lattice][z][y][x]
 * (plane 0 = a, plane 1 = b; a CC volume has only plane 0), and interpolation is written out
 * here. Same semantics as the image path: clamp-to-edge, trilinear weights in full float
 * precision. On CPUs this is much faster than PoCL's software image sampler. */
#define BCL_VOLUME_TYPE __global const float *restrict

inline __global const float *bcl_plane(BCL_VOLUME_TYPE vol, int4 dims, int lattice) {
    return vol + (size_t)lattice * dims.x * dims.y * dims.z;
}

inline float bcl_texel(__global const float *plane, int4 dims, int3 i) {
    i = clamp(i, (int3)(0), dims.xyz - 1);
    return plane[(i.z * dims.y + i.y) * dims.x + i.x];
}

/* Trilinear interpolation at p in the plane's own index units; each axis clamped once. */
inline float bcl_trilinear(__global const float *plane, int4 dims, float3 p) {
    float3 f = floor(p);
    float3 t = p - f;
    int3 hi = dims.xyz - 1;
    int3 i0 = clamp(convert_int3(f), (int3)(0), hi);
    int3 i1 = clamp(convert_int3(f) + 1, (int3)(0), hi);
    int x0 = i0.x, x1 = i1.x;
    int y0 = i0.y * dims.x, y1 = i1.y * dims.x;
    int z0 = i0.z * dims.x * dims.y, z1 = i1.z * dims.x * dims.y;
    float c00 = mix(plane[z0 + y0 + x0], plane[z0 + y0 + x1], t.x);
    float c10 = mix(plane[z0 + y1 + x0], plane[z0 + y1 + x1], t.x);
    float c01 = mix(plane[z1 + y0 + x0], plane[z1 + y0 + x1], t.x);
    float c11 = mix(plane[z1 + y1 + x0], plane[z1 + y1 + x1], t.x);
    return mix(mix(c00, c10, t.y), mix(c01, c11, t.y), t.z);
}

inline float bcl_fetch_a(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(bcl_plane(vol, dims, 0), dims, r);
}
inline float bcl_fetch_b(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(bcl_plane(vol, dims, 1), dims, r - 0.5f);
}
inline float bcl_edge(__global const float *plane, int4 dims, int3 i, int3 step, float t) {
    return mix(bcl_texel(plane, dims, i), bcl_texel(plane, dims, i + step), t);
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
