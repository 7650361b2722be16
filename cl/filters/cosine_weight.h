/* bcl: the weight of Csebfalvi's cosine-weighted B-splines (TVCG 2013), shared by
 * cwb_linear.cl and cwb_cubic.cl: f = W F_a + (1 - W) F_b with
 * W = 1/2 + (lambda/6)(cos 2 pi x + cos 2 pi y + cos 2 pi z) at r = (x, y, z) in a-index units.
 * lambda = BCL_CWB_LAMBDA, a float literal the host checks to lie in (0, 1] (default 1). At
 * lambda = 1, W is exactly 1 on a points and 0 on b points: cospi is exact at integers and
 * half-integers far from 0, the division (not * (1/6)) keeps the compiler from fusing an fma
 * that would leave W = -1.5e-8 on b, and w Fa + (1 - w) Fb (not mix) returns Fa or Fb exactly. */
#ifndef BCL_COSINE_WEIGHT_H
#define BCL_COSINE_WEIGHT_H
#ifndef BCL_CWB_LAMBDA
#define BCL_CWB_LAMBDA 1.0f
#endif

inline float bcl_cosine_weight(float3 r) {
    float c = cospi(2.0f * r.x) + cospi(2.0f * r.y) + cospi(2.0f * r.z);
    return 0.5f + BCL_CWB_LAMBDA * c / 6.0f;
}

inline float bcl_cosine_blend(float w, float fa, float fb) {
    return w * fa + (1.0f - w) * fb;
}

/* The derivatives of W fa + (1 - W) fb up to `order` (api.h's layout, a-index units) from
 * those of fa and fb (n = 4 or 10 floats each, the same order), by the product rule with
 * W_i = -(lambda pi / 3) sin 2 pi r_i and W_ii = -(2 lambda pi^2 / 3) cos 2 pi r_i (W_ij = 0):
 * f_i = W_i (fa - fb) + blend(fa_i, fb_i),
 * f_ij = W_ij (fa - fb) + W_i (fa_j - fb_j) + W_j (fa_i - fb_i) + blend(fa_ij, fb_ij). */
inline void bcl_cosine_blend_derivatives(float3 r, int order, const float *fa, const float *fb,
                                         float *d) {
    float w = bcl_cosine_weight(r);
    float k1 = -BCL_CWB_LAMBDA * M_PI_F / 3.0f, k2 = -2.0f * BCL_CWB_LAMBDA * M_PI_F * M_PI_F / 3.0f;
    float wx = k1 * sinpi(2.0f * r.x), wy = k1 * sinpi(2.0f * r.y), wz = k1 * sinpi(2.0f * r.z);
    float jump = fa[0] - fb[0];
    d[0] = bcl_cosine_blend(w, fa[0], fb[0]);
    d[1] = wx * jump + bcl_cosine_blend(w, fa[1], fb[1]);
    d[2] = wy * jump + bcl_cosine_blend(w, fa[2], fb[2]);
    d[3] = wz * jump + bcl_cosine_blend(w, fa[3], fb[3]);
    if (order >= 2) {
        float jx = fa[1] - fb[1], jy = fa[2] - fb[2], jz = fa[3] - fb[3];
        d[4] = k2 * cospi(2.0f * r.x) * jump + 2.0f * wx * jx + bcl_cosine_blend(w, fa[4], fb[4]);
        d[5] = k2 * cospi(2.0f * r.y) * jump + 2.0f * wy * jy + bcl_cosine_blend(w, fa[5], fb[5]);
        d[6] = k2 * cospi(2.0f * r.z) * jump + 2.0f * wz * jz + bcl_cosine_blend(w, fa[6], fb[6]);
        d[7] = wx * jy + wy * jx + bcl_cosine_blend(w, fa[7], fb[7]);
        d[8] = wx * jz + wz * jx + bcl_cosine_blend(w, fa[8], fb[8]);
        d[9] = wy * jz + wz * jy + bcl_cosine_blend(w, fa[9], fb[9]);
    }
}
#endif
