"""The published numbers of Domonkos & Csebfalvi ('Evaluation of the Linear Box-Spline Filter
from Trilinear Texture Samples: A Feasibility Study'), set beside ours by the report and the
benchmarks."""
from __future__ import annotations

from ..filters.registry import PAPER_FILTERS

PAPER = (
    "B. Domonkos and B. Csebfalvi, evaluation of the linear box spline by trilinear texture samples"
)
PAPER_DEVICE = "NVIDIA GeForce 8700 (Cg)"

# Table 1: texture lookups and arithmetic cost ("complexity") per evaluation.
TABLE1 = {
    "box-nearest": {"lookups": 4, "complexity": "high"},
    "box-linear": {"lookups": 2, "complexity": "high"},
    "bspline-linear": {"lookups": 2, "complexity": "low"},
    "dc-linear": {"lookups": 6, "complexity": "medium"},
}

# Table 2: frames per second at 512 x 512 (ML 64^3 x 2; Engine 256^2 x 110 x 2; Carp
# 256^2 x 512 x 2; Christmas Tree 512 x 499 x 512 x 2).
TABLE2_FPS = {
    "ML": {"box-nearest": 21.03, "box-linear": 22.90, "bspline-linear": 53.64, "dc-linear": 21.75},
    "Engine": {
        "box-nearest": 16.28,
        "box-linear": 17.18,
        "bspline-linear": 41.82,
        "dc-linear": 16.42,
    },
    "Carp": {"box-nearest": 9.22, "box-linear": 10.00, "bspline-linear": 25.07, "dc-linear": 9.19},
    "Xmas Tree": {
        "box-nearest": 5.77,
        "box-linear": 6.19,
        "bspline-linear": 6.57,
        "dc-linear": 4.61,
    },
}


def paper_ratios(dataset: str = "ML") -> dict[str, float]:
    """Each filter's fps over box-nearest's, in the paper's Table 2."""
    fps = TABLE2_FPS[dataset]
    return {name: fps[name] / fps["box-nearest"] for name in PAPER_FILTERS}
