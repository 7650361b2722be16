"""The suite's build of bcl's programs: the ray caster's programs that hold no derivatives
are built with -cl-opt-disable. PoCL then compiles them 2.5-3x sooner (a render program's
first launch is most of a cold run's time) and tiny test images run fast enough either way.
Not the other programs: with the optimizer off, a program holding a filter's derivatives
took 20x longer to compile (174 s against 8 s for bspline-cubic's gradient), and the
sampling kernels run a million points in some tests.

Installed in the test process (tests/conftest.py) and in every `bcl` child the tests start
(support/cli.py), so that a child builds the very programs the test process built: PoCL's
kernel cache serves them, and a child's frames are compared with the same build's. What
users run, the optimized render build, is built and checked by
tests/kernels/test_vectorize.py: every kernel vectorized, and its frames equal to this
build's."""
from bcl.kernels import programs

_build = programs.build


def render_programs_unoptimized(device, src, options):
    """programs.build, with -cl-opt-disable for the ray caster's programs that hold no
    derivatives."""
    render = '#line 1 "rendering/raycast.cl"' in src
    if render and not any(o.startswith("-DBCL_DERIVATIVES") for o in options):
        options = [*options, "-cl-opt-disable"]
    return _build(device, src, options)


def install() -> None:
    programs.build = render_programs_unoptimized
