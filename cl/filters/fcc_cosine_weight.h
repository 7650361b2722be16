/* bcl: the weights of the cosine-weighted FCC B-splines (CudaLattice's FCC extension of
 * Csebfalvi's cosine-weighted B-splines), shared by fcc_cwb_linear.cl and fcc_cwb_cubic.cl:
 * f = sum_s W_s F_s over the four cosets, F_s coset s's own B-spline, with
 * W_s(r) = (1/4)(1 + lambda sum_i cos 2 pi (r_i - o_si)), o_s coset s's offset (common.h's
 * table). As cos 2 pi (r_i - 1/2) = -cos 2 pi r_i, that is lambda times each axis's cosine with
 * coset s's sign e_si = 1 - 4 o_si (+1 where its offset is 0, -1 where it is 1/2). At a point of
 * coset t every cosine is e_ti, and e_s . e_t is 3 for s = t, -1 otherwise: W_t = (1 + 3
 * lambda)/4, W_s = (1 - lambda)/4, so at lambda = 1 (the default) f is coset t's own
 * interpolant there, exactly (the signs are +-1, cospi is exact at integers and
 * half-integers, the weights are 1 and 0). The signs of each axis sum to 0 over the cosets,
 * so the weights sum to 1 everywhere. lambda = BCL_CWB_LAMBDA, checked on the host to lie in
 * (0, 1]. */
#ifndef BCL_FCC_COSINE_WEIGHT_H
#define BCL_FCC_COSINE_WEIGHT_H
#ifndef BCL_CWB_LAMBDA
#define BCL_CWB_LAMBDA 1.0f
#endif

/* Coset s's sign along each axis (a constant at every call: it folds away). */
inline float3 bcl_fcc_cosine_signs(int s) {
    return (float3)(1.0f - 4.0f * bcl_coset_x(s), 1.0f - 4.0f * bcl_coset_y(s),
                    1.0f - 4.0f * bcl_coset_z(s));
}

/* W_s from the three cosines c = cos 2 pi r (once per point, shared by the four cosets). */
inline float bcl_fcc_cosine_weight(int s, float3 c) {
    float3 e = bcl_fcc_cosine_signs(s);
    return 0.25f * (1.0f + BCL_CWB_LAMBDA * (e.x * c.x + e.y * c.y + e.z * c.z));
}

inline float3 bcl_fcc_cosines(float3 r) {
    return (float3)(cospi(2.0f * r.x), cospi(2.0f * r.y), cospi(2.0f * r.z));
}

/* sum_s W_s(r) f_s: the value from the four cosets' values. */
inline float bcl_fcc_cosine_blend(float3 r, float f0, float f1, float f2, float f3) {
    float3 c = bcl_fcc_cosines(r);
    return bcl_fcc_cosine_weight(0, c) * f0 + bcl_fcc_cosine_weight(1, c) * f1
         + bcl_fcc_cosine_weight(2, c) * f2 + bcl_fcc_cosine_weight(3, c) * f3;
}

/* d += W_s f and its derivatives up to `order` (api.h's layout, a-index units), from coset
 * s's f (4 or 10 floats), by the product rule with W_s,i = -(lambda pi / 2) e_si sin 2 pi r_i,
 * W_s,ii = -lambda pi^2 e_si cos 2 pi r_i, W_s,ij = 0 (c, sn: cos and sin of 2 pi r). */
inline void bcl_fcc_cosine_add(int s, float3 c, float3 sn, int order, const float *f,
                               float *d) {
    float3 e = bcl_fcc_cosine_signs(s);
    float w = bcl_fcc_cosine_weight(s, c);
    float k1 = -0.5f * BCL_CWB_LAMBDA * M_PI_F;
    float wx = k1 * e.x * sn.x, wy = k1 * e.y * sn.y, wz = k1 * e.z * sn.z;
    d[0] += w * f[0];
    d[1] += wx * f[0] + w * f[1];
    d[2] += wy * f[0] + w * f[2];
    d[3] += wz * f[0] + w * f[3];
    if (order >= 2) {
        float k2 = -BCL_CWB_LAMBDA * M_PI_F * M_PI_F;
        d[4] += k2 * e.x * c.x * f[0] + 2.0f * wx * f[1] + w * f[4];
        d[5] += k2 * e.y * c.y * f[0] + 2.0f * wy * f[2] + w * f[5];
        d[6] += k2 * e.z * c.z * f[0] + 2.0f * wz * f[3] + w * f[6];
        d[7] += wx * f[2] + wy * f[1] + w * f[7];
        d[8] += wx * f[3] + wz * f[1] + w * f[8];
        d[9] += wy * f[3] + wz * f[2] + w * f[9];
    }
}

/* The derivatives of sum_s W_s F_s up to `order` from the four cosets' (f0..f3, n floats
 * each: BCL_DERIVATIVE_FLOATS(order), sublattice.h). */
inline void bcl_fcc_cosine_blend_derivatives(float3 r, int order, const float *f0,
                                             const float *f1, const float *f2,
                                             const float *f3, float *d) {
    float3 c = bcl_fcc_cosines(r);
    float3 sn = (float3)(sinpi(2.0f * r.x), sinpi(2.0f * r.y), sinpi(2.0f * r.z));
    #pragma unroll
    for (int k = 0; k < BCL_DERIVATIVE_FLOATS(order); ++k)
        d[k] = 0.0f;
    bcl_fcc_cosine_add(0, c, sn, order, f0, d);
    bcl_fcc_cosine_add(1, c, sn, order, f1, d);
    bcl_fcc_cosine_add(2, c, sn, order, f2, d);
    bcl_fcc_cosine_add(3, c, sn, order, f3, d);
}
#endif
