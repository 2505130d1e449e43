"""How much of the region of attraction a searched V certifies, by degree.

For each degree the script asks certify for ``region_of_attraction … with degree = d`` (the V–σ
alternation of certify/generators/roa_search.py, then the kernel's exact check) and prints the degree,
the kernel's verdict, the certified area of {V ≤ c} (from the certificate's exact V and c: the first
root of V(r·u) = c on 3600 rays, in polar coordinates; for 3 states a volume estimated on random rays),
its ratio to the reference basin, and the time of the search, of the kernel's re-check of the written
document (`certify verify`'s work) and of the whole ``certify check`` (simulation off).

    .venv/bin/python bench/roa_growth.py [--systems vanderpol hahn3] [--degrees 2 4] [--json out.json]

Van der Pol (time reversed): the reference is the inside of the unstable limit cycle, integrated
backwards in time with scipy (the cycle is stable in reverse time) and measured with the shoelace formula.
The 3-state example of Topcu, Packard and Seiler (2008): the basin's volume estimated by simulating
100 000 uniform starts in a cube, and the certified volume estimated on random rays. References are
simulation evidence, not proofs.
"""

from __future__ import annotations

import argparse
import json
import time
from fractions import Fraction

import numpy as np
import sympy
from rich.console import Console
from rich.table import Table
from scipy.integrate import solve_ivp

from certify.dsl import parse
from certify.generators.roa_search import directions, volume
from certify.kernel import verify_document
from certify.pipeline import check

VANDERPOL = """system vanderpol_growth
state x1, x2
der x1 = -x2
der x2 = x1 + (x1^2 - 1)*x2
equilibrium origin: x1 = 0, x2 = 0
certificate region_of_attraction at origin with degree = {degree}
"""

#: Topcu, Packard and Seiler (Automatica 44, 2008), the 3-state example (after Hahn).
HAHN3 = """system hahn3_growth
state x1, x2, x3
der x1 = -x2
der x2 = -x3
der x3 = -915/1000*x1 + (1 - 915/1000*x1^2)*x2 - x3
equilibrium origin: x1 = 0, x2 = 0, x3 = 0
certificate region_of_attraction at origin with degree = {degree}
"""


def vanderpol_reference() -> float:
    """The area inside the Van der Pol limit cycle: one period, integrated backwards from (1, 1)."""
    def reverse(t: float, x: np.ndarray) -> list[float]:
        return [-x[1], x[0] + (x[0] ** 2 - 1) * x[1]]

    sol = solve_ivp(reverse, (0, -60), [1.0, 1.0], rtol=1e-11, atol=1e-12, dense_output=True)
    t = np.linspace(-40, -60, 200_001)
    x = sol.sol(t)
    up = np.nonzero((x[1][:-1] < 0) & (x[1][1:] >= 0) & (x[0][:-1] < 0))[0]
    x1, x2 = sol.sol(np.linspace(t[up[0]], t[up[1]], 20_001))
    return 0.5 * abs(float(np.dot(x1[:-1], x2[1:]) - np.dot(x1[1:], x2[:-1])))


def hahn3_reference(samples: int = 100_000, half_width: float = 4.5, horizon: float = 100.0) -> float:
    """A sampled estimate of the volume of the 3-state example's basin (standard error about 4 %):
    uniform starts in the cube [−w, w]³ (about the same estimate for w = 4 and 5: the basin is inside),
    each integrated by RK4 (step 0.02) to the horizon; the fraction that ends within 1/10 of the origin
    (the linearization decays slowly, at rate 0.022) times the cube's volume."""
    x = np.random.default_rng(0).uniform(-half_width, half_width, (samples, 3))

    def f(z: np.ndarray) -> np.ndarray:
        x1, x2, x3 = z.T
        return np.column_stack([-x2, -x3, -0.915 * x1 + (1 - 0.915 * x1**2) * x2 - x3])

    h = 0.02
    for _ in range(int(horizon / h)):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = np.clip(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), -1e3, 1e3)
    return float(np.mean(np.linalg.norm(x, axis=1) < 0.1)) * (2 * half_width) ** 3


#: name → (system text, states, the reference basin's measure, what it is, degrees by default)
SYSTEMS = {
    "vanderpol": (VANDERPOL, vanderpol_reference, "area inside the limit cycle (simulation)", (2, 4, 6)),
    "hahn3": (HAHN3, hahn3_reference, "volume of the basin, sampled (100 000 starts, simulation)", (2, 4)),
}


def certified_measure(v_text: str, level: str, states: list[sympy.Symbol]) -> float:
    """The area (volume) of {V ≤ c} from the certificate's texts (sympy on certify's own output, not user
    text): polar roots on 3600 rays in the plane, a sampled estimate on 20 000 random rays otherwise."""
    names = {str(x): x for x in states}
    poly = sympy.Poly(sympy.parse_expr(v_text.replace("^", "**"), local_dict=names), *states)
    v = {m: float(c) for m, c in poly.terms()}
    return volume(v, float(Fraction(level)), directions(len(states), 3600 if len(states) == 2 else 20_000))


def run(text: str, degree: int) -> dict:
    system = parse(text.format(degree=degree), "growth")
    start = time.perf_counter()
    result = check(system, samples=0)
    total = time.perf_counter() - start
    cert = result.certificates[0]
    start = time.perf_counter()
    rechecked = verify_document(result.document).verdict
    kernel = time.perf_counter() - start
    row = {"degree": degree, "verdict": cert.verdict, "rechecked": rechecked,
           "seconds_search": round(float(cert.evidence.get("search_seconds", "nan")), 2),
           "seconds_kernel": round(kernel, 2), "seconds_total": round(total, 2)}
    if cert.verdict == "verified":
        row["measure"] = certified_measure(cert.claims["V"], cert.claims["level"], list(system.states))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", choices=sorted(SYSTEMS), default=["vanderpol", "hahn3"])
    parser.add_argument("--degrees", type=int, nargs="+", help="instead of each system's default degrees")
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    out = {}
    for name in args.systems:
        text, reference_of, what, degrees = SYSTEMS[name]
        reference = reference_of()
        rows = [run(text, d) for d in args.degrees or degrees]
        table = Table(title=f"{name}: {what} {reference:.4f}")
        for column in ("degree", "verdict", "certified", "ratio", "search (s)", "kernel re-check (s)",
                       "certify check (s)"):
            table.add_column(column, justify="right")
        for row in rows:
            measure = row.get("measure")
            table.add_row(str(row["degree"]), row["verdict"], "—" if measure is None else f"{measure:.4f}",
                          "—" if measure is None else f"{measure / reference:.1%}",
                          f"{row['seconds_search']:.1f}", f"{row['seconds_kernel']:.2f}",
                          f"{row['seconds_total']:.1f}")
        Console().print(table)
        out[name] = {"reference": reference, "rows": rows}
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(out, handle, indent=2)


if __name__ == "__main__":
    main()
