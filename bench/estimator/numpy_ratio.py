"""derivlab's uniform FIR kernel beside numpy.convolve with the same taps, in one run.

    PYTHONPATH=build/python /usr/bin/python3 bench/estimator/numpy_ratio.py [--samples N] [--taps 251]

For M = 1, 2, 3 (j = 1, window of --taps samples, newest-sample evaluation) it times, on N
uniform samples (default 10^6) of a noisy offset sine, best CPU time of --repeats:
  - numpy.convolve(y, weights[::-1], "valid")
  - derivlab.Design(...).filter(y)   (estimator::UniformFilter, its own choice of kernel)
per output sample, and prints a Markdown table with the ratio convolve / derivlab (above 1:
derivlab is faster). Checks that both agree to 1e-10 of the FIR's rounding scale sum|h_i y_i|;
exit code 1 when they do not. A benchmark to read, not a timed test.
"""
import argparse
import platform
import sys
import time

import numpy as np

import derivlab

TS_S = 1e-3
TOLERANCE = 1e-10


def best_of(repeats, f):
    """Shortest CPU time of `repeats` calls of f (CPU, not wall: the machine is shared)."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = f()
        best = min(best, time.process_time() - start)
    return best, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--taps", type=int, default=251)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    if args.taps < 2 or args.samples <= args.taps or args.repeats <= 0:
        sys.exit("need --taps >= 2, --samples > --taps and --repeats > 0")
    n = args.taps - 1
    rng = np.random.default_rng(7)
    t = np.arange(args.samples) * TS_S
    y = 10.0 + np.sin(2 * np.pi * 1.3 * t) + 0.01 * rng.standard_normal(args.samples)
    outputs = args.samples - n
    print(f"derivlab {derivlab.__version__}, numpy {np.__version__}, Python "
          f"{platform.python_version()}; {args.samples} samples, {args.taps} taps, j = 1, "
          f"CPU time best of {args.repeats}, per output sample\n")
    print("| M | numpy.convolve ns/sample | derivlab Design.filter ns/sample | ratio |")
    print("|---|---|---|---|")
    failures = []
    for order in (1, 2, 3):
        d = derivlab.Design(n=n, ts=TS_S, deriv=1, order=order)
        taps = d.weights[::-1].copy()
        s_np, ref = best_of(args.repeats, lambda: np.convolve(y, taps, "valid"))
        s_dl, out = best_of(args.repeats, lambda: d.filter(y))
        scale = np.convolve(np.abs(y), np.abs(taps), "valid")
        err = np.max(np.abs(out[n:] - ref) / scale)
        if not err <= TOLERANCE:
            failures.append(f"M={order}: filter differs from convolve by {err:.3g} of sum|h y|")
        print(f"| {order} | {1e9 * s_np / outputs:.1f} | {1e9 * s_dl / outputs:.2f} | "
              f"{s_np / s_dl:.1f}x |")
    if failures:
        print("\n" + "\n".join(failures), file=sys.stderr)
        return 1
    print(f"\nfilter equals convolve to {TOLERANCE:g} of sum|h_i y_i| for M = 1..3.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
