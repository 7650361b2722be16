"""Peak memory of `bcl render FILE --size 64x64` against the volume's size.

Each render runs in a fresh child process (its peak resident set, VmHWM, is its own); the
baseline is the same child rendering a 2 x 8^3 volume, i.e. Python, pyopencl and the kernels.
On a CPU device (PoCL) the device copy lives in host memory too, so "device copy + one host
copy" is 2x the volume. Writes docs/results/bench_render_memory.json.

    python tools/bench_render_memory.py [N] [--compare CHECKOUT_OF_THE_COMMIT_BEFORE]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = """
import sys
import bcl.cli
code = bcl.cli.main(sys.argv[1:])
for line in open('/proc/self/status'):
    if line.startswith('VmHWM'):
        print('VMHWM', int(line.split()[1]) * 1024)
sys.exit(code)
"""


def make_volume(path: Path, n: int) -> int:
    """A 2 x n^3 BCC volume of smooth data; returns its samples' bytes."""
    import numpy as np

    import bcl
    from bcl.lattice.volume import BCCVolume

    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32) / n
    a = (np.sin(6 * x) * np.cos(5 * y) + z).astype(np.float32)
    vol = BCCVolume(a, a + np.float32(0.01), spacing=(1.0, 1.0, 1.0))
    bcl.save(vol, path)
    return 2 * a.nbytes


def peak(path: Path, extra: list[str], code: str | None) -> int:
    """VmHWM of a fresh `bcl render` of `path`, bcl imported from `code` (None: this tree)."""
    env = dict(os.environ, PYTHONPATH=code or str(Path(__file__).resolve().parents[1]))
    out = subprocess.run([sys.executable, "-c", CHILD, "render", str(path), "--size", "64x64",
                          "--out", str(path.parent / "f.png"), *extra],
                         capture_output=True, text=True, check=True, env=env,
                         cwd=path.parent).stdout   # not this tree: -c puts the cwd first
    return next(int(line.split()[1]) for line in out.splitlines() if line.startswith("VMHWM"))


CASES = (("auto", "float32"), ("image", "float32"), ("buffer", "unorm16"))


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("n", type=int, nargs="?", default=256)
    p.add_argument("--compare", metavar="CHECKOUT",
                   help="also measure bcl imported from this checkout (e.g. a worktree of the "
                        "commit before), recorded as 'before'")
    p.add_argument("--out", default="docs/results/bench_render_memory.json")
    args = p.parse_args()
    codes = {"after": None, **({"before": args.compare} if args.compare else {})}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        small, big = Path(tmp) / "small.bcc.zarr", Path(tmp) / "big.bcc.zarr"
        make_volume(small, 8)
        nbytes = make_volume(big, args.n)
        for storage, precision in CASES:
            extra = ["--storage", storage, "--precision", precision]
            for label, code in codes.items():
                base, top = peak(small, extra, code), peak(big, extra, code)
                rows.append({"code": label, "storage": storage, "precision": precision,
                             "baseline_peak_bytes": base, "peak_bytes": top,
                             "extra_over_volume": round((top - base) / nbytes, 2)})
                print(json.dumps(rows[-1]), flush=True)
    result = {"volume": f"2 x {args.n}^3 float32", "volume_bytes": nbytes,
              "command": "bcl render FILE --size 64x64 --storage S --precision P",
              "measure": "VmHWM of the child minus that of the same render of 2 x 8^3",
              "rows": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
