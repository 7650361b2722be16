/* Blinn-Phong with a head light (light, view and half vector all point to the eye),
 * two-sided, for the iso-surface and for gradient-shaded DVR; in scalars (rendering/ray.h). */

/* x^s for x in [0, 1], s >= 0 (within 2e-7; 1e-5 relative at s = 128 where x^s > 1e-30),
 * in arithmetic the loop vectorizer widens (PoCL's pow, exp2 and log2 each stop a loop
 * vectorizing): log2 from the exponent bits and, for the mantissa m in [1 / sqrt 2, sqrt 2),
 * t = m - 1 times a degree-8 polynomial in t (no division); 2^y from the exponent bits and
 * a degree-5 polynomial for the fraction f in [0, 1), 1 at 0 (so 1^s = 1). Least-squares
 * fits on Chebyshev nodes, with these float32 coefficients log2(1 + t) within 2e-8 and 2^f
 * within 9e-8 relative. Below 2^-126, x counts as 0, and results below 2^-126 come out
 * as 2^-126. */
inline float bcl_pow01(float x, float s) {
    int bits = as_int(x);
    float e = (float)(((bits >> 23) & 255) - 127);
    float m = as_float((bits & 0x007fffff) | 0x3f800000);
    int big = m > 1.4142135f;
    m = big ? 0.5f * m : m;
    e += big ? 1.0f : 0.0f;
    float t = m - 1.0f;
    float log2x = e + t * (1.442695f + t * (-0.72134733f + t * (0.48091061f + t *
                  (-0.36070483f + t * (0.28791832f + t * (-0.23892034f + t * (0.21566986f +
                  t * (-0.20742104f + t * 0.12614847f))))))));
    float y = bcl_max(s * log2x, -126.0f);
    float i = bcl_floor(y), f = y - i;
    float p = 1.0f + f * (0.69315136f + f * (0.24016415f + f * (0.05580045f + f *
              (0.00901669f + f * 0.00186718f))));
    float r = p * as_float(((int)i + 127) << 23);
    return s == 0.0f ? 1.0f : (x < 1.1754944e-38f ? 0.0f : r);
}

/* The head light's diffuse term at a point of gradient (gx, gy, gz) seen along unit
 * direction (dx, dy, dz): the light is -dir, so it is |n . dir| for either side of the
 * surface (n the unit normal, +-gradient / |gradient|); a zero gradient faces the eye. */
inline float bcl_head_light(float gx, float gy, float gz, float dx, float dy, float dz) {
    float len = sqrt(gx * gx + gy * gy + gz * gz);
    float facing = len > 0.0f ? fabs(gx * dx + gy * dy + gz * dz) / len : 1.0f;
    return fmin(facing, 1.0f);
}

/* (r, g, b) lit at a point of gradient (gx, gy, gz) seen along unit direction (dx, dy, dz),
 * with material = (ambient, diffuse, specular, shininess). The normal is -gradient (values
 * above the iso-value are inside), turned to face the eye. */
inline void bcl_blinn_phong(float gx, float gy, float gz, float dx, float dy, float dz,
                            float4 material, float *r, float *g, float *b) {
    float diffuse = bcl_head_light(gx, gy, gz, dx, dy, dz);
    float specular = bcl_pow01(diffuse, material.w);
    float base = material.x + material.y * diffuse, extra = material.z * specular;
    *r = clamp(*r * base + extra, 0.0f, 1.0f);
    *g = clamp(*g * base + extra, 0.0f, 1.0f);
    *b = clamp(*b * base + extra, 0.0f, 1.0f);
}
