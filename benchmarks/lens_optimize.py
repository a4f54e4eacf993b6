"""Lens optimisation benchmark: ``python benchmarks/lens_optimize.py [REPEATS]``.

The two problems of the ``lens_optimize`` validation rows (the singlet's bending and the cemented achromat at
f/10, f = 100 mm held), optimised by :func:`imageform.optics.lens.optimize.minimise`:

1. cold: the first optimisation of each problem in the process (it compiles the merit's kernels);
2. warm: the same optimisation again on the same merit (compiled), median of REPEATS;
3. one evaluation of the merit and its reverse-mode gradient, warm, median of 50;
4. optiland's optimiser on the same problem (L-BFGS-B with finite differences, 16 hexapolar rings), once, if
   optiland is installed.

Prints one JSON line (seconds).
"""

import json
import statistics
import sys
import time

from imageform.optics.glass import D_LINE
from imageform.optics.lens.optimize import SpotMerit, minimise
from imageform.validate.experiments.lens_optimize import (
    ACHROMAT_VARIABLES,
    ACHROMAT_WAVELENGTHS,
    F_NUMBER,
    FOCAL_LENGTH,
    SINGLET_VARIABLES,
    achromat,
    optiland_optimum,
    singlet,
)


def main(repeats=5):
    out = {}
    for name, build, variables, wavelengths in (("singlet", singlet, SINGLET_VARIABLES, (D_LINE,)),
                                                ("achromat", achromat, ACHROMAT_VARIABLES, ACHROMAT_WAVELENGTHS)):
        p = build()
        start = time.perf_counter()
        m = SpotMerit(p, list(variables), focal_length=FOCAL_LENGTH, f_number=F_NUMBER, wavelengths=wavelengths)
        first = minimise(m, start=start)
        warm = []
        for _ in range(repeats):
            t = time.perf_counter()
            result = minimise(m)
            warm.append(time.perf_counter() - t)
        evals = []
        for _ in range(50):
            t = time.perf_counter()
            m.evaluate(m.x0)
            evals.append(time.perf_counter() - t)
        row = {"cold_s": first.seconds, "warm_s": statistics.median(warm), "evaluations": result.evaluations,
               "evaluation_s": statistics.median(evals), "rays": m.rays}
        try:
            _, row["optiland_s"] = optiland_optimum(p, variables, wavelengths, 16)
            row["optiland_over_warm"] = row["optiland_s"] / row["warm_s"]
        except ModuleNotFoundError:
            row["optiland_s"] = None
        out[name] = row
    print(json.dumps(out))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
