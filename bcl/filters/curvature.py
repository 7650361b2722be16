"""Principal curvatures and directions of a field's level surfaces, on the host, from the
rows `bcl.sample(..., derivatives=2)` returns: curvature shading computes k1 and k2 in its
kernel (cl/rendering/curvature.h) but never the directions, which need an eigenvector."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

# bcl.sample's row: value, gradient (3), Hessian h_xx, h_yy, h_zz, h_xy, h_xz, h_yz
ROW = 10
# the (i, j) entries of the 3 x 3 Hessian, each taken from this column of the row
HESSIAN_COLUMNS = np.array([[4, 7, 8], [7, 5, 9], [8, 9, 6]])


def principal_curvatures(
    derivatives: ArrayLike,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(k1, k2, e1, e2) of the level surface through each row of `derivatives`, an (N, 10)
    array as `bcl.sample(volume, points, filter, derivatives=2)` returns (world units).

    The shape operator on the tangent plane, as curvature shading's kernel: with the
    gradient g, the Hessian H, n = g / |g| and (t1, t2) an orthonormal basis of the plane
    normal to n, k1 >= k2 are the eigenvalues of the 2 x 2 matrix -[t1 t2]^T H [t1 t2] / |g|
    (those of -P H P / |g| but the normal's 0, P = I - n n^T), e1 and e2 their unit
    eigenvectors in world (x, y, z): tangent, orthogonal, with e1 x e2 = n. Sign: values at
    or above the iso-value are inside, so g points inwards and a convex surface has positive
    curvatures (k1 = k2 = 1 / R on a sphere of radius R whose inside is brighter); where the
    inside holds the lower values, both change sign. k1 = k2: any such pair. Returned as
    float64: k1, k2 (N,), e1, e2 (N, 3). A zero gradient has no surface: k1 = k2 = 0 (as in
    the kernel) and e1, e2 NaN; a row with a non-finite derivative has none either: all NaN."""
    d = np.asarray(derivatives)
    if d.ndim != 2 or d.shape[1] != ROW or not np.issubdtype(d.dtype, np.floating):
        raise ValueError(f"derivatives must be an (N, {ROW}) float array, bcl.sample(..., "
                         f"derivatives=2)'s rows, got shape {d.shape} of dtype {d.dtype}")
    d = d.astype(np.float64)
    finite = np.isfinite(d[:, 1:]).all(axis=1)
    d[~finite, 1:] = 0.0   # computed as no surface, then NaN
    g, h = d[:, 1:4], d[:, HESSIAN_COLUMNS]
    size = np.linalg.norm(g, axis=1)
    surface = size > 0
    n = np.divide(g, size[:, None], out=np.zeros_like(g), where=surface[:, None])
    tangents = tangent_basis(n)                                     # (N, 3, 2)
    inv = np.divide(1.0, size, out=np.zeros_like(size), where=surface)
    shape = -np.einsum("nia,nij,njb->nab", tangents, h, tangents) * inv[:, None, None]
    k, v = np.linalg.eigh(shape)                                    # ascending: k2, k1
    e2, e1 = (np.einsum("nia,na->ni", tangents, v[:, :, c]) for c in (0, 1))
    flip = np.einsum("ni,ni->n", np.cross(e1, e2), n) < 0
    e2[flip] *= -1.0
    e1[~surface] = e2[~surface] = np.nan
    k[~finite] = np.nan
    return k[:, 1], k[:, 0], e1, e2


def tangent_basis(n: np.ndarray) -> np.ndarray:
    """(N, 3, 2): two orthonormal columns normal to each unit n (any pair where n is 0),
    crossed with the axis n leans on least, so that the cross product never vanishes."""
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    t1 = np.cross(n, axis)
    length = np.linalg.norm(t1, axis=1, keepdims=True)
    t1 = np.where(length > 0, t1 / np.where(length > 0, length, 1.0), np.eye(3)[1])
    t2 = np.cross(n, t1)
    t2 = np.where(np.linalg.norm(t2, axis=1, keepdims=True) > 0, t2, np.eye(3)[2])
    return np.stack([t1, t2], axis=-1)
