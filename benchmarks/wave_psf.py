"""Wave PSF benchmark: ``python benchmarks/wave_psf.py [REPEATS]``.

The wave-optics PSF (:func:`imageform.optics.lens.psf`) of the double Gauss at f/4, 10 deg off axis, 550 nm, at
256^2 pupil samples (a 512^2 FFT): the whole call (chief-ray aiming, the coarse pass and polynomial map, the
Newton-refined grid trace, the FFT), after one warm-up call that compiles the kernel. Target: under a second.
Prints one JSON line with the median and the fastest time (s).
"""

import json
import math
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
LENS = HERE.parent / "scenes" / "lenses" / "dgauss.50mm.dat"


def main(repeats=5):
    from imageform.optics import lens as real_lens

    p = real_lens.load_prescription(LENS)
    p = p.with_stop(real_lens.stop_diameter_for_f_number(p, 4.0))
    field = ("angle", math.radians(10.0))
    real_lens.psf(p, field, 550e-9, pupil_samples=256)          # warm-up: kernel compilation
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        image, _ = real_lens.psf(p, field, 550e-9, pupil_samples=256)
        times.append(time.perf_counter() - start)
    print(json.dumps({"benchmark": "wave_psf_256", "median_s": statistics.median(times), "min_s": min(times),
                      "repeats": repeats, "fft": image.shape[0]}))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
