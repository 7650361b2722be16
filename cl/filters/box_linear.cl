/* Linear BCC box spline from 2 trilinear fetches (Domonkos & Csebfalvi, Eq. 19 and the Cg
 * listing): the a-edge r1-r2 and the b-edge r3-r4 of the tetrahedron are each read with one
 * linear fetch, and the two results are blended by 2y. */
float box_linear(BCL_VOLUME_PARAMS, float3 r) {
    float3 base = round(r);
    float3 d = r - base;
    float3 a = fabs(d);
    float3 s = sign(d);

    float x = fmax(a.x, fmax(a.y, a.z));
    float z = fmin(a.x, fmin(a.y, a.z));
    float y = bcl_median3(a.x, a.y, a.z);

    /* e_pi(1) and e_pi(3) as in the Cg macros; on ties the matching t is exactly 0. */
    float3 e1 = (float3)(a.x == x, a.y == x, a.z == x);
    float3 e3 = (float3)(a.x == z && a.x != x && a.x != y,
                         a.y == z && a.y != x && a.y != y,
                         a.z == z && a.z != x && a.z != y);

    float two_y = 2.0f * y;
    float tA = bcl_div(x - y, 1.0f - two_y);
    float tB = bcl_div(z - y, two_y);
    float fA = bcl_fetch_a(BCL_VOLUME_ARGS, base + tA * s * e1);
    float fB = bcl_fetch_b(BCL_VOLUME_ARGS, base + s * (0.5f + tB * e3));
    return mix(fA, fB, two_y);
}
