"""derivlab.estimate on non-uniform timestamps against numpy.polyfit on each window, and the
streaming estimator against the batch estimate."""
from math import factorial

import numpy as np
import pytest

import derivlab


def jittered(count=400, ts=0.01, jitter=0.3, seed=7):
    rng = np.random.default_rng(seed)
    t = 1.0 + np.cumsum(ts * (1.0 + jitter * rng.uniform(-1.0, 1.0, count)))
    y = np.sin(3.0 * t) + 0.5 * t ** 2 + 1e-3 * rng.standard_normal(count)
    return t, y


def polyfit_derivative(t_win, y_win, order, deriv, t_eval):
    """The j-th derivative at t_eval of numpy.polyfit's order-M fit (times centred on t_eval
    for conditioning)."""
    coeffs = np.polynomial.polynomial.polyfit(t_win - t_eval, y_win, order)
    return factorial(deriv) * coeffs[deriv]


@pytest.mark.parametrize("order,deriv,at", [(1, 1, None), (2, 1, None), (2, 2, "center"),
                                            (3, 1, 0.1), (2, 0, "end")])
def test_causal_estimates_equal_polyfit_on_each_window(order, deriv, at):
    ts, n = 0.01, 20
    t, y = jittered(ts=ts)
    kwargs = {} if at is None else {"at": at}
    est, t_eval, status = derivlab.estimate(t, y, deriv=deriv, order=order, window=n * ts, ts=ts,
                                            **kwargs)
    assert est.shape == t_eval.shape == status.shape == t.shape
    assert set(status) <= {"ready", "degraded", "not-ready"}
    checked = 0
    for k in np.flatnonzero(status != "not-ready"):
        # The window of the sample k: every sample in [t_k - T - 0.01 Ts, t_k].
        inside = (t >= t[k] - n * ts - 0.01 * ts) & (t <= t[k])
        ref = polyfit_derivative(t[inside], y[inside], order, deriv, t_eval[k])
        assert est[k] == pytest.approx(ref, rel=1e-7, abs=1e-7), k
        checked += 1
    assert checked > 300
    assert np.all(np.isnan(est[status == "not-ready"]))


def test_offline_estimates_equal_polyfit_on_the_window_reaching_past_them():
    ts, n, order, deriv = 0.01, 20, 1, 1
    t, y = jittered(ts=ts)
    est, t_eval, status = derivlab.estimate(t, y, deriv=deriv, order=order, window=n * ts, ts=ts,
                                            mode="offline")
    lead = (n + 1) // 2
    ready = np.flatnonzero(status != "not-ready")
    assert ready.size > 300
    for k in ready:
        end = t[k + lead]  # the window ends lead samples after the one it is stamped at
        inside = (t >= end - n * ts - 0.01 * ts) & (t <= end)
        ref = polyfit_derivative(t[inside], y[inside], order, deriv, t_eval[k])
        assert est[k] == pytest.approx(ref, rel=1e-7, abs=1e-7), k


def test_ts_defaults_to_the_median_spacing():
    t = np.arange(100) * 0.02
    y = 3.0 * t
    a = derivlab.estimate(t, y, window=0.2)
    b = derivlab.estimate(t, y, window=0.2, ts=0.02)
    np.testing.assert_allclose(a[0], b[0], rtol=1e-12)
    np.testing.assert_allclose(a[0][10:], 3.0, rtol=1e-9)


def test_bad_rows_are_refused_and_reported():
    t = np.arange(50) * 0.01
    y = np.sin(t)
    t[20] = t[19]      # duplicate time
    y[30] = np.nan     # missing value
    t[40] = t[38]      # older than the row before
    est, t_eval, status = derivlab.estimate(t, y, window=0.05, ts=0.01)
    assert status[20] == "rejected-duplicate-time"
    assert status[30] == "rejected-not-finite"
    assert status[40] == "rejected-out-of-order"
    assert np.isnan(est[[20, 30, 40]]).all() and np.isnan(t_eval[[20, 30, 40]]).all()


@pytest.mark.parametrize("order,at", [(1, "end"), (2, "center"), (3, 0.05)])
def test_streaming_and_batch_agree(order, at):
    ts, n = 0.01, 12
    t, y = jittered(count=200, ts=ts)
    t = t.copy()
    y = y.copy()
    y[50] = np.inf
    t[90] = t[89]
    s = derivlab.Streaming(n=n, ts=ts, order=order, at=at)
    d, t_eval, status = s.push_many(t, y)
    assert d.shape == (t.size, order + 1)
    for deriv in range(order + 1):
        est, t_eval_b, status_b = derivlab.estimate(t, y, deriv=deriv, order=order,
                                                    window=n * ts, ts=ts, at=at)
        np.testing.assert_array_equal(d[:, deriv], est)
        np.testing.assert_array_equal(t_eval, t_eval_b)
        np.testing.assert_array_equal(status, status_b)
    one = derivlab.Streaming(n=n, ts=ts, order=order, at=at)
    for i in range(t.size):
        d_i, t_i, status_i = one.push(t[i], y[i])
        np.testing.assert_array_equal(d_i, d[i])
        assert status_i == status[i]
        assert t_i == t_eval[i] or (np.isnan(t_i) and np.isnan(t_eval[i]))
    assert one.counters["rejected_non_finite"] == 1
    assert one.counters["rejected_duplicate"] == 1
    assert one.counters["accepted"] == t.size - 2


@pytest.mark.parametrize("spacing", [0.5, "irregular"])
def test_samples_denser_than_ts_fill_the_window(spacing):
    """Samples closer together than ts: the window of n*ts holds more than n+1 of them, and
    every estimate once the window is spanned equals numpy.polyfit on the samples in it."""
    ts, n, order = 0.01, 10, 2
    rng = np.random.default_rng(4)
    steps = np.full(300, 0.5 * ts) if spacing == 0.5 else ts * rng.uniform(0.1, 0.9, 300)
    t = 2.0 + np.cumsum(steps)
    y = np.sin(3.0 * t) + 0.5 * t ** 2
    d, t_eval, status = derivlab.Streaming(n=n, ts=ts, order=order).push_many(t, y)
    spanned = t - t[0] >= n * ts - 0.01 * ts  # a sample at the window start, within 1% of ts
    assert np.all(status[spanned] == "ready")
    assert np.all(status[~spanned] == "not-ready")
    for i in np.flatnonzero(spanned)[::7]:
        win = t >= t[i] - n * ts - 0.01 * ts
        win &= t <= t[i]
        assert win.sum() > n + 1
        assert d[i, 1] == pytest.approx(polyfit_derivative(t[win], y[win], order, 1, t[i]),
                                        rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("call,needle", [
    (lambda: derivlab.estimate([0, 1, 2], [0, 1], window=1.0), "length"),
    (lambda: derivlab.estimate(np.zeros((3, 2)), np.zeros((3, 2)), window=1.0), "dimensional"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=2.5), "whole number"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=2.5, ts=1.0), "window"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=0.0), "window"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=2, mode="later"), "mode"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=2, mode="offline",
                               at="end"), "offline"),
    (lambda: derivlab.estimate(np.arange(10.0), np.arange(10.0), window=2, deriv=3, order=2),
     "order"),
    (lambda: derivlab.estimate([0.0, np.nan], [1.0, 2.0], window=1.0), "usable"),
    (lambda: derivlab.Streaming(n=0, ts=0.01, order=1), "n"),
    (lambda: derivlab.Streaming(n=10, ts=-1.0), "ts_s"),
    (lambda: derivlab.Streaming(n=10, ts=0.01).push_many([0.0, 1.0], [1.0]), "length"),
])
def test_bad_input_raises_value_error(call, needle):
    with pytest.raises(ValueError, match=needle):
        call()


@pytest.mark.parametrize("order,deriv,at,ts", [(1, 1, None, 0.01), (2, 1, "center", 0.01),
                                               (3, 2, 0.05, None), (2, 0, None, None)])
def test_estimate_without_refused_rows_equals_the_general_path_bit_for_bit(order, deriv, at, ts):
    """Input with no refused row takes the fast path (no sorting or copies); the same input with
    a NaN, a duplicate and an out-of-order row added takes the general one. A refused row leaves
    the estimator as it was, so every other row must come out exactly the same, in value,
    instant and status, gaps (degraded windows) and start-up included."""
    n = 12
    # Without ts the window must be a whole number of the median spacing: little jitter then.
    t, y = jittered(count=300, ts=0.01, jitter=0.3 if ts else 1e-4)
    t = np.concatenate([t[:150], t[150:] + 0.05])  # a gap: degraded estimates after it
    kwargs = {} if at is None else {"at": at}
    fast = derivlab.estimate(t, y, deriv=deriv, order=order, window=n * 0.01, ts=ts, **kwargs)
    t2, y2 = list(t), list(y)
    for k, (tk, yk) in ((200, (t[199] - 0.003, 1.0)),   # older than the row before
                        (100, (t[99], 2.0)),             # the same time as the row before
                        (40, (t[39] + 0.001, np.nan))):  # not finite
        t2.insert(k, tk)
        y2.insert(k, yk)
    general = derivlab.estimate(np.array(t2), np.array(y2), deriv=deriv, order=order,
                                window=n * 0.01, ts=ts, **kwargs)
    inserted = [40, 101, 202]  # where the three rows ended up
    assert list(general[2][inserted]) == ["rejected-not-finite", "rejected-duplicate-time",
                                          "rejected-out-of-order"]
    kept = np.setdiff1d(np.arange(len(t2)), inserted)
    assert set(fast[2]) == {"not-ready", "ready", "degraded"}
    for a, b in zip(fast, general):
        np.testing.assert_array_equal(a, b[kept])  # NaN where NaN, every other value equal
    assert np.array_equal(fast[0].view(np.uint64), general[0][kept].view(np.uint64))
    assert fast[2].dtype == np.dtype("<U9") and general[2].dtype == np.dtype("<U23")
    assert np.all(fast[2] == general[2][kept])


def test_push_many_equals_push_bit_for_bit_with_every_status():
    ts, n, order = 0.01, 12, 2
    t, y = jittered(count=300, ts=ts)
    t = np.concatenate([t[:150], t[150:] + 0.05]).copy()
    y = y.copy()
    y[40], t[100], t[200] = np.nan, t[99], t[199] - 0.003
    d, t_eval, status = derivlab.Streaming(n=n, ts=ts, order=order).push_many(t, y)
    one = derivlab.Streaming(n=n, ts=ts, order=order)
    rows = [one.push(t[i], y[i]) for i in range(t.size)]
    assert np.array_equal(d.view(np.uint64), np.array([r[0] for r in rows]).view(np.uint64))
    assert np.array_equal(t_eval.view(np.uint64), np.array([r[1] for r in rows]).view(np.uint64))
    assert list(status) == [r[2] for r in rows]
    assert {"not-ready", "ready", "degraded", "rejected-not-finite", "rejected-duplicate-time",
            "rejected-out-of-order"} == set(status)
    assert status.dtype == np.dtype("<U23")


def test_push_many_from_several_threads_counts_every_sample_once():
    # push_many runs without the GIL: threads sharing one Streaming take turns, so each of
    # their samples is accepted or refused exactly once and the result of each call is whole.
    import threading

    threads, per_thread, ts = 4, 200_000, 1e-3
    stream = derivlab.Streaming(n=50, ts=ts, order=2)
    results = [None] * threads

    def work(k):
        # Each thread's block of times lies after the previous thread's block, so a block is
        # accepted whole when it comes after the blocks before it and refused whole (out of
        # order) when a later block already went in.
        t = (k * per_thread + np.arange(per_thread)) * ts
        results[k] = stream.push_many(t, np.sin(t))

    workers = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    c = stream.counters
    assert c["accepted"] + c["rejected_out_of_order"] == threads * per_thread
    for _, _, status in results:
        # a call saw either only its own samples, in order, or only refusals
        refused = status == "rejected-out-of-order"
        assert refused.all() or not refused.any()
    assert c["accepted"] == per_thread * sum(
        1 for _, _, status in results if not (status == "rejected-out-of-order").any())
