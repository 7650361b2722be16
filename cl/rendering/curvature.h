/* Curvature shading (iso, shading 'curvature'; built with BCL_CURVATURE and
 * BCL_DERIVATIVES=2, so only its own program carries any of this): the principal
 * curvatures k1 >= k2 of the iso-surface at a hit from the filter's exact gradient g and
 * Hessian H there (one evaluation per hit, none per march step), and the colour of a 2D
 * colormap over (k1, k2). In scalars, for the skeleton's vectorized gradient loop
 * (rendering/ray.h). */
#ifdef BCL_CURVATURE

/* d[0] the value at world (x, y, z), d[1..3] its gradient and d[4..9] its Hessian h_xx,
 * h_yy, h_zz, h_xy, h_xz, h_yz, all in world units (the chain rule through the a-index, as
 * the device API scales them). */
inline void bcl_value_hessian(BCL_RAY_PARAMS, float x, float y, float z, float *d) {
    BCL_NAME3(bcl_, BCL_FILTER, _hess_index)(BCL_VOLUME_ARGS, BCL_UPLOADED_POSITION(x, y, z), d);
    bcl_derivatives_to_world(bcl_volume_make((int4)(0), (float2)(0.0f, 1.0f), (float4)(0.0f),
                                             view->inv_spacing), 2, d);
}

/* k1 >= k2 from d (bcl_value_hessian's layout): the two eigenvalues of -P H P / |g| other
 * than the normal's 0, with n = g / |g| and P = I - n n^T (Kindlmann et al. 2003). Values
 * at or above the iso-value are inside, so g points inwards and a convex surface (a ball)
 * has k1, k2 > 0: 1 / R on a sphere of radius R. Taken from the trace T = k1 + k2 and the
 * squared norm F = k1^2 + k2^2 of -P H P / |g|, without forming P:
 *   tr(P H P) = tr H - n.Hn,   |P H P|^2 = |H|^2 - 2 |Hn|^2 + (n.Hn)^2,
 * k = (T +- sqrt(2F - T^2)) / 2. A zero gradient gives k1 = k2 = 0. */
inline void bcl_principal_curvatures(const float *d, float *k1, float *k2) {
    float gx = d[1], gy = d[2], gz = d[3];
    float hxx = d[4], hyy = d[5], hzz = d[6], hxy = d[7], hxz = d[8], hyz = d[9];
    float len = sqrt(gx * gx + gy * gy + gz * gz);
    float inv = len > 0.0f ? 1.0f / len : 0.0f;
    float nx = gx * inv, ny = gy * inv, nz = gz * inv;
    float ax = hxx * nx + hxy * ny + hxz * nz;   /* a = H n */
    float ay = hxy * nx + hyy * ny + hyz * nz;
    float az = hxz * nx + hyz * ny + hzz * nz;
    float nhn = nx * ax + ny * ay + nz * az;
    float h2 = hxx * hxx + hyy * hyy + hzz * hzz + 2.0f * (hxy * hxy + hxz * hxz + hyz * hyz);
    float trace = -(hxx + hyy + hzz - nhn) * inv;
    float norm2 = (h2 - 2.0f * (ax * ax + ay * ay + az * az) + nhn * nhn) * inv * inv;
    float root = sqrt(bcl_max(2.0f * norm2 - trace * trace, 0.0f));
    *k1 = 0.5f * (trace + root);
    *k2 = 0.5f * (trace - root);
}

/* The colormap: the hue from the shape index s = atan2(k1 + k2, k1 - k2) / (pi / 2) in
 * [-1, 1] (-1 cup, -1/2 valley, 0 saddle, 1/2 ridge, 1 cap), piecewise linear through the
 * five colours below; mixed from a neutral grey (flat) to that hue by the curvedness
 * sqrt((k1^2 + k2^2) / 2) times `scale` (a length: fully coloured where the radius of
 * curvature is `scale` or less), at most 1. With `lines`, ridge and valley lines: darkened
 * to black as k1 (a ridge) or -k2 (a valley) goes from 1 / scale to 1.5 / scale, where the
 * surface bends more sharply than the fully coloured radius. Scalar (atan2 is a call): the
 * finish's. */
#define BCL_CURVATURE_GREY 0.8f
__constant float bcl_shape_colours[5][3] = {
    {0.20f, 0.35f, 1.00f},   /* cup */
    {0.10f, 0.80f, 0.90f},   /* valley */
    {0.30f, 0.85f, 0.30f},   /* saddle */
    {1.00f, 0.85f, 0.20f},   /* ridge */
    {1.00f, 0.25f, 0.15f},   /* cap */
};

inline void bcl_curvature_colour(float k1, float k2, float scale, int lines, float *r,
                                 float *g, float *b) {
    float s = atan2(k1 + k2, k1 - k2) * 0.63661977f;   /* 2 / pi */
    float x = clamp(2.0f * (s + 1.0f), 0.0f, 4.0f);     /* 0..4 over the five colours */
    int i = min((int)x, 3);
    float f = x - i;
    float mix = fmin(sqrt(0.5f * (k1 * k1 + k2 * k2)) * scale, 1.0f);
    float line = lines ? clamp(2.0f * (fmax(k1, -k2) * scale - 1.0f), 0.0f, 1.0f) : 0.0f;
    float rgb[3];
    for (int c = 0; c < 3; ++c) {
        float hue = bcl_shape_colours[i][c] + f * (bcl_shape_colours[i + 1][c] -
                                                   bcl_shape_colours[i][c]);
        rgb[c] = (BCL_CURVATURE_GREY + mix * (hue - BCL_CURVATURE_GREY)) * (1.0f - line);
    }
    *r = rgb[0]; *g = rgb[1]; *b = rgb[2];
}
#endif
