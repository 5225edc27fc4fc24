"""fem against dmesh on the wrinkled state: relative difference of the finest levels, from a cross store.

Prints, for ε = 1e-7, 2e-7, 4e-7 (L̃ = 4, default start), fem/dmesh − 1 in % for λ, A, the energy gain,
U − U_TFT and the peak compression, at equal ε and at equal ε/ε_c (fem solved at ε·F, F = ε_c^fem/ε_c^dmesh
as printed in the equal-ε/ε_c header of ``bench_wrinkled_cross.py --matched``).  This is the table "What it
says" of benchmarks/RESULTS_wrinkled_cross.md, which had this script pasted verbatim; run it from the
repository root after the bench:

    python benchmarks/bench_wrinkled_cross.py --results /tmp/cross3 --fem-levels -1 0 --matched
    python benchmarks/wrinkled_cross_differences.py --store /tmp/cross3/ci [--fem-max-level 0]

For fem's ci 0 as the finest level the store must not yet hold its ci +1 rows, or pass
``--fem-max-level 0`` (the filter ``level <= 0`` for fem that the RESULTS file asks for).  It only reads
the store; it solves nothing.
"""

from __future__ import annotations

import argparse

import numpy as np

from repro.results import Store
from repro.studies import with_energy_over_tft


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", default="/tmp/cross3/ci", help="the bench's store (<results>/ci)")
    ap.add_argument("--F", type=float, default=1.075522, help="ε_c fem / ε_c dmesh (the bench prints it)")
    ap.add_argument("--fem-max-level", type=int, default=None,
                    help="ignore fem rows above this level (e.g. 0: fem's ci 0 as its finest level)")
    args = ap.parse_args()
    o = Store(args.store).observations()
    w = with_energy_over_tft(o[o.L == 4])
    w = w[w.start == "default"]
    if args.fem_max_level is not None:
        w = w[(w.solver != "fem") | (w.level <= args.fem_max_level)]
    F = args.F  # ε_c fem / ε_c dmesh

    def finest(s, e, rtol=1e-9):
        return w[(w.solver == s) & np.isclose(w.eps, e, rtol=rtol, atol=0)].sort_values("level").iloc[-1]

    for e in (1e-7, 2e-7, 4e-7):
        d, f, m = finest("dmesh", e), finest("fem", e), finest("fem", e * F, 1e-4)
        print(e, [f"{k}: {100 * (f[k] / d[k] - 1):+.0f} % / {100 * (m[k] / d[k] - 1):+.0f} %" for k in
                  ("wrinkle_wavelength", "wrinkle_amplitude", "energy_gain", "U_minus_tft",
                   "peak_compression_mid")])


if __name__ == "__main__":
    main()
