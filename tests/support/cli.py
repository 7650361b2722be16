"""Running `bcl` as a user does (a fresh process) and checking its one-line errors. The
children build as the suite does (support/suite_build.py): the same programs, so PoCL's
kernel cache serves what this process built."""
import subprocess
import sys
from pathlib import Path

TESTS = str(Path(__file__).resolve().parents[1])
# what a child runs first: the suite's build of bcl's programs
SUITE_BUILD = (f"import sys; sys.path.insert(0, {TESTS!r}); import support.suite_build; "
               "support.suite_build.install(); ")
MAIN = "import sys; from bcl.cli import main; sys.exit(main(sys.argv[1:]))"

# `python -m bcl.cli` for a child the test will Ctrl-C: SIGINT's Python handler installed
# first, so the child raises KeyboardInterrupt even where this run inherited SIGINT ignored
# (a job a non-interactive shell started in the background), without a preexec_fn (unsafe
# in a process with threads, as OpenCL's)
SIGINT_FIRST = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
INTERRUPTIBLE = SIGINT_FIRST + SUITE_BUILD + MAIN


def interruptible_bcl(*args: str, users_build: bool = False) -> list[str]:
    """The argv that runs `bcl ARGS` as `python -m bcl.cli ARGS` does, interruptibly;
    `users_build`: with the optimized build users run, not the suite's (for a test of how
    long a frame's tiles take: unoptimized, a first tile runs ten times longer)."""
    code = SIGINT_FIRST + ("" if users_build else SUITE_BUILD) + MAIN
    return [sys.executable, "-c", code, *args]


def one_line(err: str, words: str) -> None:
    """`err` is exactly one `bcl: error:` line holding `words` (no traceback)."""
    err = err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    assert "Traceback" not in err, err


def render_refused(args: list[str], words: str, tmp_path, capsys) -> None:
    """`bcl render ARGS` run in this process (its programs this process's) exits 2 with one
    `bcl: error:` line holding `words`, writing nothing into tmp_path."""
    import bcl.cli

    out = tmp_path / "f.png"
    assert bcl.cli.main(["render", *args, "--out", str(out), "--size", "8x8"]) == 2
    one_line(capsys.readouterr().err, words)
    assert list(tmp_path.iterdir()) == []


def bcl_argv(*args: str) -> list[str]:
    """The argv that runs `bcl ARGS` as `python -m bcl.cli ARGS` does, in the suite's build."""
    return [sys.executable, "-c", SUITE_BUILD + MAIN, *args]


def run_bcl(*args: str, env: dict | None = None, cwd=None) -> subprocess.CompletedProcess:
    """`bcl ARGS` in a child (bcl_argv) with captured text output."""
    return subprocess.run(bcl_argv(*args), env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=120)
