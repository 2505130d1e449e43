"""Work on 1 and on 2 processes, side by side in one run: a large simulation campaign and the main job.

- **campaign**: ``certify.simulate.double_check`` of the region-of-attraction certificate of
  systems/vanderpol.sys with ``--samples`` starts (default 2 000), ``workers = 1`` against ``workers = 2``;
  the evidence must be the same (``seconds`` aside), and the cost per trajectory is printed;
- **systems**: ``certify check`` of every system (the main job without reports, ``--no-cache``), with
  ``--workers 1`` against ``--workers 2``, the proofs compared byte for byte.

Each pair runs in turn, so a change of the machine's load touches both alike; the ratio is
``wall(1) / wall(2)`` (target ≥ 1.7 on 2 idle cores). The generator's certificate is made once, before any
timing.

    .venv/bin/python bench/scaling.py [--samples 10000] [--skip-systems]
"""

from __future__ import annotations

import argparse
import filecmp
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _campaign(samples: int) -> list[tuple[str, float, Any]]:
    from certify import load
    from certify.generators import GENERATORS
    from certify.simulate import double_check

    system = load(ROOT / "systems" / "vanderpol.sys")
    (request,) = [r for r in system.certificates if r.kind == "region_of_attraction"]
    generated = GENERATORS[request.kind](system, request)
    assert generated.certified_set is not None
    rows = []
    for workers in (1, 2):
        start = time.perf_counter()
        sim = double_check(system, generated.certified_set, samples=samples, workers=workers)
        rows.append((f"workers = {workers}", time.perf_counter() - start,
                     {k: v for k, v in sim.evidence.items() if k != "seconds"}))
    return rows


def _systems() -> list[tuple[str, float, Path]]:
    rows = []
    for workers in ("1", "2"):
        out = Path(tempfile.mkdtemp(prefix=f"scaling{workers}-"))
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "certify.cli", "check", "systems/", "--expect-failure",
                        "systems/expected_failures/", "--no-reports", "--no-cache", "--workers", workers,
                        "--proofs", str(out)], cwd=ROOT, check=False, capture_output=True)
        rows.append((f"--workers {workers}", time.perf_counter() - start, out))
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=2_000)
    parser.add_argument("--skip-systems", action="store_true", help="the campaign only")
    args = parser.parse_args()
    campaign = _campaign(args.samples)
    (_, one, first), (_, two, second) = campaign
    same = first == second
    print(f"campaign, vanderpol region of attraction, {args.samples} starts:")
    for label, wall, _ in campaign:
        print(f"  {label}: {wall:8.2f} s  ({1e3 * wall / args.samples:.2f} ms per trajectory)")
    print(f"  ratio {one / two:.2f}x, evidence identical: {same}")
    ok = same
    if not args.skip_systems:
        (_, one, a), (_, two, b) = _systems()
        names = sorted(p.relative_to(a) for p in a.rglob("*.cert.json"))
        identical = names == sorted(p.relative_to(b) for p in b.rglob("*.cert.json")) and all(
            filecmp.cmp(a / n, b / n, shallow=False) for n in names)
        print(f"main job, {len(names)} proofs: --workers 1 {one:.1f} s, --workers 2 {two:.1f} s, "
              f"ratio {one / two:.2f}x, proofs identical: {identical}")
        ok = ok and identical
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
