"""Speed of the derivlab Python module beside scipy, in one run on one machine.

    PYTHONPATH=build/python /usr/bin/python3 bench/python/speed.py [--samples N] [--loop-samples K]

Times, on N uniform samples (default 10^6) of a noisy sine, with a causal first-derivative
estimator of 251 taps (n = 250) and polynomial order M = 1, 2, 3:
  - derivlab.estimate(t, y, deriv=1, order=M, window=n*ts, ts=ts)      (causal, newest sample)
  - scipy.signal.lfilter with the same taps (derivlab.Design(...).weights, newest first)
  - scipy.signal.savgol_filter with the same window and order, deriv=1, mode="interp"
    (a centred estimate: timed only, it refers to other instants)
  - derivlab.Streaming(...).push_many(t, y)
  - a Python loop over Streaming.push, on K samples (default 10^4), scaled to N
and prints a Markdown table of CPU times (best of --repeats). It checks that estimate equals lfilter to 1e-9 of the largest
|lfilter| where both are defined (from the 251st sample on), and push_many's derivative too;
exit code 1 when they differ. A benchmark to read, not a timed test.
"""
import argparse
import os
import platform
import sys
import time

import numpy as np
import scipy
import scipy.signal

import derivlab

TAPS = 251
TS_S = 1e-3
TOLERANCE = 1e-9


def best_of(repeats, f):
    """The shortest CPU time of `repeats` calls of f, and f's last result. CPU time (user and
    system, page faults included) rather than wall time: on a machine shared with builds the
    wall time mostly measures the wait for a core."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = f()
        best = min(best, time.process_time() - start)
    return best, result


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--loop-samples", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if args.samples <= TAPS or args.loop_samples <= 0 or args.repeats <= 0:
        sys.exit(f"--samples must exceed {TAPS}, --loop-samples and --repeats be positive")

    rng = np.random.default_rng(12)
    t = np.arange(args.samples) * TS_S
    y = np.sin(2 * np.pi * 1.5 * t) + 0.01 * rng.standard_normal(args.samples)
    n = TAPS - 1
    window_s = n * TS_S
    loop_n = min(args.loop_samples, args.samples)

    rows = []  # (method, M, samples, seconds for args.samples, note)
    failures = []
    for order in (1, 2, 3):
        design = derivlab.Design(n=n, ts=TS_S, deriv=1, order=order, at="end")
        b = design.weights[::-1].copy()  # lfilter: b[0] weighs the newest sample

        s_lf, ref = best_of(args.repeats, lambda: scipy.signal.lfilter(b, [1.0], y))
        s_sg, _ = best_of(args.repeats, lambda: scipy.signal.savgol_filter(
            y, TAPS, order, deriv=1, delta=TS_S, mode="interp"))
        s_est, (est, _, status) = best_of(args.repeats, lambda: derivlab.estimate(
            t, y, deriv=1, order=order, window=window_s, ts=TS_S))

        def stream_many():
            return derivlab.Streaming(n=n, ts=TS_S, order=order).push_many(t, y)

        s_many, (d_many, _, _) = best_of(args.repeats, stream_many)

        def stream_loop():
            s = derivlab.Streaming(n=n, ts=TS_S, order=order)
            push = s.push
            for i in range(loop_n):
                push(t[i], y[i])

        s_loop, _ = best_of(1, stream_loop)

        scale = np.max(np.abs(ref[n:]))
        defined = np.arange(args.samples) >= n
        for name, values in (("estimate", est), ("push_many", d_many[:, 1])):
            both = defined & np.isfinite(values)
            if both.sum() < args.samples - n:
                failures.append(f"M={order} {name}: {args.samples - n - both.sum()} samples "
                                f"from the {TAPS}th on have no estimate")
            err = np.max(np.abs(values[both] - ref[both])) / scale
            if not err <= TOLERANCE:
                failures.append(f"M={order} {name}: differs from lfilter by {err:.3g} of "
                                f"max|lfilter| (tolerance {TOLERANCE:g})")
        if not np.all(status[n:] == "ready"):
            failures.append(f"M={order} estimate: not every status from the {TAPS}th sample on is ready")

        rows += [("scipy.signal.lfilter", order, args.samples, s_lf, ""),
                 ("scipy.signal.savgol_filter (interp)", order, args.samples, s_sg, ""),
                 ("derivlab.estimate (causal)", order, args.samples, s_est, ""),
                 ("derivlab.Streaming.push_many", order, args.samples, s_many, ""),
                 ("Python loop over Streaming.push", order, loop_n,
                  s_loop * args.samples / loop_n, f" (timed on {loop_n}, scaled)")]

    print(f"derivlab {derivlab.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"Python {platform.python_version()}; {cpu_name()}, {os.cpu_count()} CPUs; "
          f"{args.samples} samples, {TAPS} taps, j = 1, best of {args.repeats}; ratio: the "
          f"time over lfilter's at the same M (below 1 is faster)\n")
    print("| method | M | samples | seconds (CPU) | ns/sample | ratio vs lfilter |")
    print("|---|---|---|---|---|---|")
    lfilter_s = {r[1]: r[3] for r in rows if r[0] == "scipy.signal.lfilter"}
    for method, order, samples, seconds, note in rows:
        print(f"| {method} | {order} | {samples}{note} | {seconds:.4f} | "
              f"{1e9 * seconds / args.samples:.1f} | {seconds / lfilter_s[order]:.3f} |")
    if failures:
        print("\n" + "\n".join(failures), file=sys.stderr)
        return 1
    print(f"\nestimate and push_many equal lfilter to {TOLERANCE:g} of max|lfilter| for M = 1..3.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
