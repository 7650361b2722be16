/* Linear DC-spline (Domonkos & Csebfalvi 2010): trilinear interpolation on the dense CC
 * lattice of spacing h/2, whose mixed-parity points are the mean of their two BCC neighbours
 * along the odd-one-out axis. In one dense cell the all-even corner E is an a sample, the
 * all-odd corner O a b sample, and the six mixed corners each average the corner sample
 * with one more sample of the same sub-lattice along one axis. Each of those three pairs
 * per sub-lattice is one linear fetch along a lattice edge: 6 lookups. */
float dc_linear(BCL_VOLUME_PARAMS, float3 r) {
    float3 q = 2.0f * r;                       /* dense index units */
    float3 lo = floor(q);
    float3 odd = lo - 2.0f * floor(0.5f * lo);  /* parity of the cell's lower corner */
    float3 E = lo + odd;                        /* the all-even corner */
    float3 dir = 1.0f - 2.0f * odd;             /* from E into the cell */
    float3 u = fabs(q - E);                     /* trilinear coordinates from E */
    float3 v = 1.0f - u;

    int3 step = convert_int3(dir);
    int3 ea = convert_int3(0.5f * E);           /* a-index of E */
    int3 eb = ea + min(step, (int3)(0));        /* b-index of O = E + dir */

    /* Dense-corner weights: wa0 at E, wa.i at E + dir_i e_i (mixed: mean of a(E) and
     * a(E + 2 dir_i e_i)); wb0 at O, wb.i at O - dir_i e_i (mean of b(O), b(O - 2 dir_i e_i)). */
    float wa0 = v.x * v.y * v.z;
    float3 wa = u * (float3)(v.y * v.z, v.x * v.z, v.x * v.y);
    float wb0 = u.x * u.y * u.z;
    float3 wb = v * (float3)(u.y * u.z, u.x * u.z, u.x * u.y);

    /* Split the corner weight evenly over the three fetches of its sub-lattice. */
    float3 ca = wa0 / 3.0f + wa;
    float3 cb = wb0 / 3.0f + wb;
    float3 ta = (float3)(bcl_div(0.5f * wa.x, ca.x), bcl_div(0.5f * wa.y, ca.y), bcl_div(0.5f * wa.z, ca.z));
    float3 tb = (float3)(bcl_div(0.5f * wb.x, cb.x), bcl_div(0.5f * wb.y, cb.y), bcl_div(0.5f * wb.z, cb.z));
    int3 sx = (int3)(step.x, 0, 0), sy = (int3)(0, step.y, 0), sz = (int3)(0, 0, step.z);

    return ca.x * bcl_edge_a(BCL_VOLUME_ARGS, ea, sx, ta.x)
         + ca.y * bcl_edge_a(BCL_VOLUME_ARGS, ea, sy, ta.y)
         + ca.z * bcl_edge_a(BCL_VOLUME_ARGS, ea, sz, ta.z)
         + cb.x * bcl_edge_b(BCL_VOLUME_ARGS, eb, -sx, tb.x)
         + cb.y * bcl_edge_b(BCL_VOLUME_ARGS, eb, -sy, tb.y)
         + cb.z * bcl_edge_b(BCL_VOLUME_ARGS, eb, -sz, tb.z);
}
