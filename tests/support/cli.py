"""Running `bcl` as a user does (a fresh process) and checking its one-line errors."""
import subprocess
import sys

# `python -m bcl.cli` for a child the test will Ctrl-C: SIGINT's Python handler installed
# first, so the child raises KeyboardInterrupt even where this run inherited SIGINT ignored
# (a job a non-interactive shell started in the background), without a preexec_fn (unsafe
# in a process with threads, as OpenCL's)
INTERRUPTIBLE = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
                 "from bcl.cli import main; sys.exit(main(sys.argv[1:]))")


def interruptible_bcl(*args: str) -> list[str]:
    """The argv that runs `bcl ARGS` as `python -m bcl.cli ARGS` does, interruptibly."""
    return [sys.executable, "-c", INTERRUPTIBLE, *args]


def one_line(err: str, words: str) -> None:
    """`err` is exactly one `bcl: error:` line holding `words` (no traceback)."""
    err = err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    assert "Traceback" not in err, err


def run_bcl(*args: str, env: dict | None = None, cwd=None) -> subprocess.CompletedProcess:
    """`python -m bcl.cli ARGS` with captured text output."""
    return subprocess.run([sys.executable, "-m", "bcl.cli", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=120)
