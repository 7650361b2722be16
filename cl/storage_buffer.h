/* Buffer storage: the volume is a __global float array of planes [lattice][z][y][x]
 * (plane 0 = a, plane 1 = b; a CC volume has only plane 0), and interpolation is written out
 * here. Same semantics as the image path: clamp-to-edge, trilinear weights in full float
 * precision. On CPUs this is much faster than PoCL's software image sampler. */
#define BCL_VOLUME_TYPE __global const float *restrict

inline float bcl_texel(BCL_VOLUME_TYPE vol, int4 dims, int lattice, int3 i) {
    i = clamp(i, (int3)(0), dims.xyz - 1);
    return vol[(((size_t)lattice * dims.z + i.z) * dims.y + i.y) * dims.x + i.x];
}

/* Trilinear interpolation at p in the plane's own index units. */
inline float bcl_trilinear(BCL_VOLUME_TYPE vol, int4 dims, int lattice, float3 p) {
    float3 f = floor(p);
    float3 t = p - f;
    int3 i = convert_int3(f);
    float c000 = bcl_texel(vol, dims, lattice, i);
    float c100 = bcl_texel(vol, dims, lattice, i + (int3)(1, 0, 0));
    float c010 = bcl_texel(vol, dims, lattice, i + (int3)(0, 1, 0));
    float c110 = bcl_texel(vol, dims, lattice, i + (int3)(1, 1, 0));
    float c001 = bcl_texel(vol, dims, lattice, i + (int3)(0, 0, 1));
    float c101 = bcl_texel(vol, dims, lattice, i + (int3)(1, 0, 1));
    float c011 = bcl_texel(vol, dims, lattice, i + (int3)(0, 1, 1));
    float c111 = bcl_texel(vol, dims, lattice, i + (int3)(1, 1, 1));
    float c00 = mix(c000, c100, t.x), c10 = mix(c010, c110, t.x);
    float c01 = mix(c001, c101, t.x), c11 = mix(c011, c111, t.x);
    return mix(mix(c00, c10, t.y), mix(c01, c11, t.y), t.z);
}

inline float bcl_fetch_a(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(vol, dims, 0, r);
}
inline float bcl_fetch_b(BCL_VOLUME_PARAMS, float3 r) {
    BCL_COUNT();
    return bcl_trilinear(vol, dims, 1, r - 0.5f);
}
inline float bcl_fetch_a_nearest(BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    return bcl_texel(vol, dims, 0, i);
}
inline float bcl_fetch_b_nearest(BCL_VOLUME_PARAMS, int3 i) {
    BCL_COUNT();
    return bcl_texel(vol, dims, 1, i);
}
