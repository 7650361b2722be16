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
#endif
