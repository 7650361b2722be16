"""The report's frame settings per mode as docs/report.md states them ("Images in every
mode"), written out independently of bcl.report.measure.frame_settings, and the report's
camera per dataset, for the tests that re-render the report's frames."""
import bcl

CAMERA = {"ml": (30.0, 20.0), "stent": (90.0, 5.0)}   # (azimuth, elevation), docs/report.md

# The filters of the suite's one report run (tests/report/conftest.py): the paper's four
# (Table 1 and 2 hold their rows), the CC twins with the skipped stent cells and the
# prefiltered column, and the cheapest FCC filter (its twin ML 51^3 x 4, "What each lattice
# buys" with three lattices, FCC's quasi-interpolant). The report's subject is its
# measurements and tables, which are the same code for every filter; each filter's rendering
# in every mode is tested in tests/rendering/test_modes.py. Every filter's program would be
# built (three modes, two datasets): six more minutes on two cores.
QUICK_FILTERS = ("box-nearest", "box-linear", "bspline-linear", "dc-linear", "cc-trilinear",
                 "cc-tricubic", "fcc-trilinear")
ML_EDGES = {"bcc": 64, "cc": 81, "fcc": 51}   # ML at equal samples (docs/report.md)


def ml_volumes():
    """The report's ML on each lattice at (about) 2 x 64^3 samples, by lattice name."""
    return {lat: bcl.datasets.marschner_lobb(n, lattice=lat) for lat, n in ML_EDGES.items()}


def volume_of(name, volumes):
    """The volume of `volumes` (by lattice) that filter `name` renders; analytic: BCC's."""
    return volumes[bcl.FILTERS[name].lattice if name in bcl.FILTERS else "bcc"]


def documented(mode, iso, bcc):
    """The docs' settings of `mode` for a dataset whose BCC volume is `bcc` (for each frame
    of it: a BCC filter's, its CC twin's, the analytic signal's)."""
    lo = float(min(bcc.a.min(), bcc.b.min()))
    hi = float(max(bcc.a.max(), bcc.b.max()))
    h2 = min(bcc.spacing) / 2
    if mode == "iso":   # Table 2's frame: the step is the default of the filter's volume
        return dict(iso=iso, refine=False)
    if mode == "dvr":
        opacity = [(iso - 0.1 * (hi - lo), 0.0), (iso, 0.3), (hi, 0.3)]
        colours = (iso - 0.1 * (hi - lo), iso + 0.5 * (hi - iso))
        return dict(step=h2, tf=bcl.TransferFunction.from_colormap(
            "magma", opacity, value_range=colours, reference_step=h2))
    return dict(step=h2, window=((lo + hi) / 2, hi - lo))
