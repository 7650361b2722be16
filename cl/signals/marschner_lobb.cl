/* The analytic Marschner-Lobb signal and its gradient in world coordinates (BCL_ML_FM,
 * BCL_ML_ALPHA), for reference renderings: the same formula as bcl.signals.marschner_lobb. */
float bcl_signal(float3 p) {
    float r = hypot(p.x, p.y);
    float rho = cos(2.0f * M_PI_F * BCL_ML_FM * cos(M_PI_F * r / 2.0f));
    return (1.0f - sin(M_PI_F * p.z / 2.0f) + BCL_ML_ALPHA * (1.0f + rho)) /
           (2.0f * (1.0f + BCL_ML_ALPHA));
}

float3 bcl_signal_gradient(float3 p) {
    float r = hypot(p.x, p.y);
    float k = 1.0f / (2.0f * (1.0f + BCL_ML_ALPHA));
    /* d rho / d r = 2 pi fM sin(2 pi fM cos(pi r/2)) sin(pi r/2) pi/2; times x/r, y/r.
     * sin(pi r/2)/r -> pi/2 at r = 0. */
    float sinc = r > 1e-6f ? sin(M_PI_F * r / 2.0f) / r : M_PI_F / 2.0f;
    float radial = BCL_ML_ALPHA * 2.0f * M_PI_F * BCL_ML_FM *
                   sin(2.0f * M_PI_F * BCL_ML_FM * cos(M_PI_F * r / 2.0f)) * sinc * (M_PI_F / 2.0f);
    return k * (float3)(radial * p.x, radial * p.y, -(M_PI_F / 2.0f) * cos(M_PI_F * p.z / 2.0f));
}
