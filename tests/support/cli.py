"""Running `bcl` as a user does (a fresh process) and checking its one-line errors."""
import signal
import subprocess
import sys


def interruptible() -> None:
    """preexec_fn for a child the test will Ctrl-C: SIGINT back to its default action, so
    the child's Python installs its KeyboardInterrupt handler even where this run inherited
    SIGINT ignored (a job a non-interactive shell started in the background)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def one_line(err: str, words: str) -> None:
    """`err` is exactly one `bcl: error:` line holding `words` (no traceback)."""
    err = err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bcl: error:") and words in err, err
    assert "Traceback" not in err, err


def run_bcl(*args: str, env: dict | None = None, cwd=None) -> subprocess.CompletedProcess:
    """`python -m bcl.cli ARGS` with captured text output."""
    return subprocess.run([sys.executable, "-m", "bcl.cli", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=120)
