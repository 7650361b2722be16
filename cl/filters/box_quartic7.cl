/* The 7-direction quartic BCC box spline (bcc7's filter: the four nearest-neighbour
 * directions and the three axes) from its piecewise polynomials (box_quartic7_pieces.h,
 * derived exactly by tools/derive_box7.py), one nearest fetch per lattice point its support
 * reaches: 30 (the support's volume 15 times the lattice's density 2). Value, gradient and
 * Hessian come from the same 30 samples (box_frame.h). */

/* Sample of table point j (coset q.w: 0 a, 1 b). */
inline float bcl_box7_sample(BCL_VOLUME_PARAMS, bcl_box_frame f, int j) {
    float4 q = bcl_box7_q[j];
    return bcl_fetch_coset_nearest(convert_int(q.w), BCL_VOLUME_ARGS,
                                   bcl_box_frame_index(f, q));
}

#define BCL_BOX7_WEIGHTS_OF(K, FIRST, END) BCL_BOX_WEIGHTS_OF(bcl_box7_q, bcl_m7, K, FIRST, END)
#define BCL_BOX7_DERIVATIVES_OF(K, FIRST, END) \
    BCL_BOX_DERIVATIVES_OF(bcl_box7_q, bcl_m7, K, FIRST, END)

float bcl_box_quartic7_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_box_frame f = bcl_box_frame_at(r);
    float w[BCL_BOX7_POINTS];
    BCL_BOX7_PIECES(BCL_BOX7_WEIGHTS_OF)
    float sum = 0.0f;
    #pragma unroll
    for (int j = 0; j < BCL_BOX7_POINTS; ++j)
        sum += w[j] * bcl_box7_sample(BCL_VOLUME_ARGS, f, j);
    return sum;
}

/* Built only where a program asks for derivatives (api.h's condition): the 13 pieces' nine
 * partials are most of the filter's code, which the value-only programs (every render
 * program) then do not compile. */
#if defined(BCL_DERIVATIVES) && BCL_DERIVATIVES >= 1
inline void bcl_box_quartic7_derivatives(BCL_VOLUME_PARAMS, float3 r, int order, float *d) {
    bcl_box_frame f = bcl_box_frame_at(r);
    float s[BCL_BOX7_POINTS];
    #pragma unroll
    for (int j = 0; j < BCL_BOX7_POINTS; ++j)
        s[j] = bcl_box7_sample(BCL_VOLUME_ARGS, f, j);
    float c[10] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    BCL_BOX7_PIECES(BCL_BOX7_DERIVATIVES_OF)
    bcl_box_frame_derivatives(f, c, order, d);
}
void bcl_box_quartic7_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quartic7_derivatives(BCL_VOLUME_ARGS, r, 1, d);
}
#if BCL_DERIVATIVES >= 2
void bcl_box_quartic7_hess_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_box_quartic7_derivatives(BCL_VOLUME_ARGS, r, 2, d);
}
#endif
#endif
