/* FCC trilinear B-spline: the mean of the four cosets' trilinear interpolants, one trilinear
 * fetch each (bcl_fetch_coset reads coset s at its own index r - offset): 4 fetches. Each
 * term is a quarter before the sum, so values within float32 never overflow to inf. Not
 * interpolating: a coset's sample is averaged with the other three cosets' interpolants. */
float bcl_fcc_trilinear_index(BCL_VOLUME_PARAMS, float3 r) {
    return 0.25f * bcl_fetch_coset(0, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(1, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(2, BCL_VOLUME_ARGS, r)
         + 0.25f * bcl_fetch_coset(3, BCL_VOLUME_ARGS, r);
}
