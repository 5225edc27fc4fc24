"""fem on the fine tiers, nested on the level below (RESULTS_wrinkled_fem.md §15): the ε chain of the class
PY on standard COARSE down to EPS, then its minimum prolonged to standard FINE and Newton there, every solve
with newton's 200-step cap — ``wrinkled_fem_companion.py`` with the companion's x and y lines both
COARSE's.  Counts, not timings.

    python benchmarks/wrinkled_fem_nested_fine.py EPS COARSE FINE PY     # e.g. 1.5e-8 -1 0 1
"""

from __future__ import annotations

import sys

from wrinkled_fem_companion import main  # this folder is on sys.path when run as a script

if __name__ == "__main__":
    eps, coarse, fine, py = float(sys.argv[1]), *map(int, sys.argv[2:5])
    main(eps, coarse, coarse, fine, py, 200)
