/* bcl's device API for a user's own kernels (docs/kernel-api.md). Build with the options of
 * bcl.kernels.device_api(filter, storage): -I <bcl.kernels.include_dir()>, the storage
 * (BCL_STORAGE_IMAGE with its BCL_LAYOUT_*, or BCL_STORAGE_BUFFER) and the filter
 * (BCL_FILTER=<name>, with the BCL_USES_* helpers and parameters it needs), and the
 * samples' precision (BCL_PRECISION_UNORM16 / _HALF; float32 without). One filter per
 * program: PoCL crashes when one kernel picks between two samplers at run time.
 * Everything defined here is named bcl_* or BCL_*; no pragma is left in effect after it. */
#ifndef BCL_H
#define BCL_H
#define BCL_VERSION 1   /* the device API's version: raised when a signature changes */

#if !defined(BCL_STORAGE_IMAGE) && !defined(BCL_STORAGE_BUFFER)
#error "bcl.h: define BCL_STORAGE_IMAGE or BCL_STORAGE_BUFFER: build with bcl.kernels.device_api(filter, storage).options"
#endif
#if defined(BCL_STORAGE_IMAGE) && !defined(BCL_LAYOUT_RG) && !defined(BCL_LAYOUT_INTERLEAVED) && !defined(BCL_LAYOUT_CC) && !defined(BCL_LAYOUT_RGBA)
#error "bcl.h: BCL_STORAGE_IMAGE needs BCL_LAYOUT_RG, BCL_LAYOUT_INTERLEAVED, BCL_LAYOUT_CC or BCL_LAYOUT_RGBA: build with bcl.kernels.device_api(filter, storage).options"
#endif
#if !defined(BCL_COSETS) || !defined(BCL_COSET_OFFSETS)
#error "bcl.h: define BCL_COSETS and BCL_COSET_OFFSETS (the lattice's coset table): build with bcl.kernels.device_api(filter, storage).options"
#endif
#ifndef BCL_FILTER
#error "bcl.h: define BCL_FILTER=<name> (a filter of bcl.FILTERS): build with bcl.kernels.device_api(filter, storage).options"
#endif

#ifdef __clang__
#pragma clang diagnostic push   /* common.h's -Wpass-failed setting ends with bcl.h */
#endif

#include "common.h"
#ifdef BCL_STORAGE_IMAGE
#include "storage/image.h"
#else
#include "storage/buffer.h"
#endif

/* the shared helpers a filter needs (Filter.includes), in their dependency order */
#ifdef BCL_USES_SUBLATTICE
#include "filters/sublattice.h"
#endif
#ifdef BCL_USES_TRICUBIC
#include "filters/tricubic.h"
#endif
#ifdef BCL_USES_COSINE_WEIGHT
#include "filters/cosine_weight.h"
#endif
#ifdef BCL_USES_FCC_COSINE_WEIGHT
#include "filters/fcc_cosine_weight.h"
#endif
#ifdef BCL_USES_BOX_FRAME
#include "filters/box_frame.h"
#endif
#ifdef BCL_USES_BOX_QUINTIC_PIECES
#include "filters/box_quintic_pieces.h"
#endif
#ifdef BCL_USES_BOX_QUARTIC7_PIECES
#include "filters/box_quartic7_pieces.h"
#endif
#ifdef BCL_USES_FCC_BOX6_PIECES
#include "filters/fcc_box6_pieces.h"
#endif
#ifdef BCL_USES_BOX_QUINTIC
#include "filters/box_quintic.h"
#endif

#define BCL_STRING(x) #x
#define BCL_FILTER_FILE(name) BCL_STRING(filters/name.cl)
#include BCL_FILTER_FILE(BCL_FILTER)

#include "api.h"

#ifdef __clang__
#pragma clang attribute pop   /* pushed in common.h: bcl's helpers are inlined, not the user's code */
#pragma clang diagnostic pop
#endif

/* bcl's own internals, which take names from their caller's scope: not for user code */
#undef BCL_VOLUME_PARAMS
#undef BCL_VOLUME_ARGS
#undef BCL_VOLUME_KERNEL_PARAMS
#undef BCL_KERNEL_QUANT
#endif
