#!/usr/bin/python3
"""Compares the monitor's reports (and the lab's events) of a lab run across network namespaces
with the same lab on loopback; used by netns_lab_test.sh. Prints what it compared; exit 1 with
the variant, the field and both values when a check fails.

  netns_check.py chen REF_DIR RUN_DIR            same lab, other network: within the noise
  netns_check.py chen-loss REF_DIR RUN_DIR       the same, under packet loss: nothing lost either
                                                 (deadline misses printed, not checked)
  netns_check.py chen-partition RUN_DIR          liveliness lost and regained, estimates resumed
  netns_check.py chen-secure RUN_DIR EST_M1_CFG EST_M2_CFG STRANGER_FLAGS OPERATOR_FLAGS
                                                 the secured lab complete, the stranger (no
                                                 credentials) recorded none of it and changed
                                                 nothing, the operator's change applied
  netns_check.py pendulum REF_DIR RUN_DIR        lockstep: the same results bit for bit
  netns_check.py pendulum-partition RUN_DIR      a 2 s partition while balancing: backup switch
                                                 or safe stop, the experiment ended
  netns_check.py pendulum-loss REF_DIR RUN_DIR   the same under packet loss (a backup switch is
                                                 named, and fails the comparison)

A *_DIR holds monitor/report.json and monitor/aligned.csv (and events.log, `derivlab lab events --json`, for the pendulum).
"""
import csv
import json
import math
import re
import sys

import numpy as np

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
    return ok


def report(d):
    with open(f"{d}/monitor/report.json") as f:
        return json.load(f)


def aligned(d):
    with open(f"{d}/monitor/aligned.csv") as f:
        return {int(row["seq"]): row for row in csv.DictReader(f)}


def variants(r):
    return {v["id"]: v for v in r["variants"]}


def ls_weights(deriv, order, n):
    """The least-squares FIR weights of the j-th derivative at the newest of n+1 samples (in
    units of Ts); only their shape matters here."""
    t = np.arange(-n, 1, dtype=float)
    vander = np.vander(t, order + 1, increasing=True)
    coef_rows = np.linalg.pinv(vander)  # coefficients c_k = coef_rows[k] . y
    return math.factorial(deriv) * coef_rows[deriv]


def std_rel_error(v, ts_s):
    """Standard error of noise_std_measured relative to itself, from the variant's FIR: the
    residual r = h * noise is coloured, so N samples carry fewer than N independent ones.
    Var(s^2)/sigma^4 = (2/N) sum_l rho(l)^2 (rho: the autocorrelation of h), and the relative
    error of s is half that of s^2."""
    n = round(v["window_s"] / ts_s)
    h = ls_weights(v["deriv"], v["order"], n)
    acf = np.correlate(h, h, mode="full") / np.dot(h, h)
    samples = sum(s["noise_samples"] for s in v["segments"])
    return math.sqrt(np.sum(acf**2) / (2.0 * samples))


def print_variant(label, v):
    print(f"  {label:9} {v['id']:12} received {v['received']:6} seq gaps {v['sequence_gaps']:3} "
          f"source gaps {v['source_gaps']:3} deadline misses {v['deadline_misses']:4} "
          f"delay {v['delay_measured_s'] * 1e3:7.3f} ms noise std {v['noise_std_measured']:.6g} "
          f"liveliness lost {v['liveliness_lost']} latency p50/p99 {v.get('latency_p50_s', math.nan) * 1e3:.2f}/"
          f"{v.get('latency_p99_s', math.nan) * 1e3:.2f} ms")


def same_estimates(ref_dir, run_dir, ref, run):
    """On the sequence numbers both runs hold, the estimates are the same numbers: bit for bit
    when both estimators started from the same sample, else within a few ulps (the streaming
    estimator's rounding depends on where it started)."""
    a, b = aligned(ref_dir), aligned(run_dir)
    common = sorted(set(a) & set(b))
    check(len(common) > 1000, f"aligned.csv: only {len(common)} sequence numbers in common")
    for vid in variants(ref):
        va, vb = variants(ref)[vid], variants(run)[vid]
        exact = va["segments"][0]["first_seq"] == vb["segments"][0]["first_seq"]
        col = f"{vid}_estimate"
        n = differ = 0
        worst = 0.0
        for s in common:
            x, y = a[s][col], b[s][col]
            if x == "" or y == "":
                continue
            n += 1
            if x != y:
                differ += 1
                worst = max(worst, abs(float(x) - float(y)) / max(abs(float(x)), 1e-300))
        how = "bit for bit" if exact else "within 1e-9 (other first sample)"
        print(f"  {vid}: {n} estimates at the same sequence numbers, {differ} differ "
              f"(largest relative difference {worst:.3g}); required {how}")
        check(n > 1000, f"{vid}: only {n} estimates in common")
        if exact:
            check(differ == 0, f"{vid}: {differ} of {n} estimates differ from loopback")
        else:
            check(worst <= 1e-9, f"{vid}: estimates differ from loopback by {worst:.3g} (relative)")


def chen(ref_dir, run_dir, lossy):
    ref, run = report(ref_dir), report(run_dir)
    ts = ref["ts_s"]
    rv, nv = variants(ref), variants(run)
    check(set(rv) == set(nv), f"variants {sorted(nv)} instead of {sorted(rv)}")
    for vid in sorted(set(rv) & set(nv)):
        a, b = rv[vid], nv[vid]
        print_variant("loopback", a)
        print_variant("hosts", b)
        # Nothing is lost, on a healthy network or a lossy one (reliable topics: the writers keep
        # what a repair needs): no gap, and every estimate number of the span arrived.
        network = "under packet loss" if lossy else "on a healthy network"
        check(b["sequence_gaps"] == 0 and b["source_gaps"] == 0,
              f"{vid}: gaps {b['sequence_gaps']}/{b['source_gaps']} {network}")
        span = sum(s["last_seq"] - s["first_seq"] + 1 for s in b["segments"])
        check(b["received"] == span,
              f"{vid}: received {b['received']} of the {span} estimates of its segments {network}")
        # Deadline misses are counted, not required to be 0: a repaired packet comes late.
        print(f"  {vid}: deadline misses {b['deadline_misses']} (loopback {a['deadline_misses']})")
        # The delay is a least-squares shift over the last 2 s: both runs measure the same
        # estimator on the same trajectory, so they agree to well within a sample (Ts).
        check(abs(a["delay_measured_s"] - b["delay_measured_s"]) <= ts,
              f"{vid}: delay {b['delay_measured_s']} s vs loopback {a['delay_measured_s']} s (tolerance Ts = {ts} s)")
        # The noise std of each run is an estimate with a known standard error (std_rel_error);
        # as independent estimates their difference stays within 4 standard errors of it.
        tol = 4.0 * math.hypot(std_rel_error(a, ts), std_rel_error(b, ts))
        rel = abs(b["noise_std_measured"] - a["noise_std_measured"]) / a["noise_std_measured"]
        print(f"  {vid}: noise std differs by {rel:.2%} from loopback (tolerance {tol:.2%}: 4 standard errors)")
        check(rel <= tol, f"{vid}: noise std {b['noise_std_measured']} vs loopback {a['noise_std_measured']}: "
                          f"{rel:.2%} > {tol:.2%}")
    for ch, t in run["truth"].items():
        check(t["missing"] == 0, f"ground truth {ch}: {t['missing']} samples missing")
    # The measurement stream (reliable, 1 s of history) reaches the estimators whole, loss or not.
    for s in run["services"]:
        if s["kind"] == "estimator":
            print(f"  {s['service']}: measurements in {s['samples_in']}, gaps {s['gaps']}, lost {s['samples_lost']}")
            check(s["gaps"] == 0 and s["samples_lost"] == 0,
                  f"{s['service']}: the measurement stream had {s['gaps']} gaps, {s['samples_lost']} lost")
    same_estimates(ref_dir, run_dir, ref, run)
    print(f"  monitor estimate reader: {run['estimate_reader']}")


def chen_partition(run_dir):
    run = report(run_dir)
    services = {s["service"]: s for s in run["services"]}
    for name in ("est-m1", "est-m2"):
        s = services.get(name)
        if not check(s is not None, f"no health of {name} in the report"):
            continue
        print(f"  {name}: liveliness of the plant's writer lost {s['liveliness_lost']}, regained "
              f"{s['liveliness_regained']}; samples in {s['samples_in']}, lost {s['samples_lost']}")
        check(s["liveliness_lost"] >= 1, f"{name}: the partition was not seen (liveliness_lost 0)")
        check(s["liveliness_regained"] >= 1, f"{name}: the plant's writer never came back")
    # The monitor's own health: its readers lost the writers across the link and got them back
    # (a run that only ends loses them too, but regains none).
    m = services.get("monitor")
    if check(m is not None, "no health of the monitor in the report"):
        print(f"  monitor: liveliness of writers lost {m['liveliness_lost']}, regained {m['liveliness_regained']}; "
              f"estimate reader {run['estimate_reader']}")
        check(m["liveliness_lost"] >= 1 and m["liveliness_regained"] >= 1,
              f"monitor: liveliness lost {m['liveliness_lost']}, regained {m['liveliness_regained']}: the partition was not seen")
    rows = aligned(run_dir)
    last = max(rows)
    for v in run["variants"]:
        print_variant("partition", v)
        # Estimates resumed: the variant has estimates in the last second of the run, which
        # ended seconds after the link came back.
        tail = [s for s in rows if s > last - round(1.0 / run["ts_s"])]
        got = sum(1 for s in tail if rows[s][f"{v['id']}_estimate"] != "")
        print(f"  {v['id']}: {got} estimates in the last {len(tail)} samples of the run")
        check(got > len(tail) // 2, f"{v['id']}: estimates did not resume after the partition ({got} in the last second)")


def configured_order(path):
    """The order M of the one variant an estimator config lists."""
    with open(path) as f:
        m = re.search(r"\border:\s*(\d+)", f.read())
    if not m:
        sys.exit(f"{path}: no variant order found")
    return int(m.group(1))


def change_of(flags):
    """'--id m2 --order 3' -> ('m2', 3)."""
    words = flags.split()
    return words[words.index("--id") + 1], int(words[words.index("--order") + 1])


# What a participant without credentials must not receive from the secured lab.
SECURED_STREAMS = ("derivlab/measurement", "derivlab/ground_truth", "derivlab/estimate",
                   "derivlab/variant_summary", "derivlab/estimator_control_reply")


def chen_secure(run_dir, est_configs, stranger_flags, operator_flags):
    """The secured lab across the hosts is complete; the stranger's recording holds none of its
    streams; the stranger's variant change was not applied, the operator's was."""
    run = report(run_dir)
    rv = variants(run)
    ordered = {}
    for path in est_configs:
        with open(path) as f:
            vid = re.search(r'variant\s*\{\s*id:\s*"([^"]+)"', f.read()).group(1)
        ordered[vid] = configured_order(path)
    check(set(rv) == set(ordered), f"variants {sorted(rv)} instead of {sorted(ordered)}")
    for vid in sorted(rv):
        v = rv[vid]
        print_variant("secure", v)
        print(f"  {vid}: first estimate at seq {v['segments'][0]['first_seq']} (the plant does not wait for its readers)")
        check(v["received"] > 0, f"{vid}: no estimate reached the monitor")
        check(v["sequence_gaps"] == 0 and v["source_gaps"] == 0,
              f"{vid}: gaps {v['sequence_gaps']}/{v['source_gaps']} on a healthy network")
        span = sum(s["last_seq"] - s["first_seq"] + 1 for s in v["segments"])
        check(v["received"] == span, f"{vid}: received {v['received']} of the {span} estimates of its segments")
    for ch, t in run["truth"].items():
        check(t["missing"] == 0, f"ground truth {ch}: {t['missing']} samples missing")
    # Every service's health crossed the secured network (one plant, the estimators, the monitor),
    # the stranger's recorder's did not.
    kinds = sorted(s["kind"] for s in run["services"])
    want = sorted(["plant", "monitor"] + ["estimator"] * len(est_configs))
    print(f"  health heard from: {', '.join(s['service'] + ' (' + s['kind'] + ')' for s in run['services'])}")
    check(kinds == want, f"health of {kinds} reached the monitor, not of {want}")
    for s in run["services"]:
        if s["kind"] == "estimator":
            print(f"  {s['service']}: measurements in {s['samples_in']}, gaps {s['gaps']}, lost {s['samples_lost']}")
            check(s["samples_in"] > 0 and s["gaps"] == 0 and s["samples_lost"] == 0,
                  f"{s['service']}: measurements in {s['samples_in']}, {s['gaps']} gaps, {s['samples_lost']} lost")
    # The variants' orders at the end of the run.
    sid, sorder = change_of(stranger_flags)
    oid, oorder = change_of(operator_flags)
    check(sorder != ordered.get(sid) and oorder != ordered.get(oid), "a change that changes nothing proves nothing")
    if sid in rv:
        print(f"  {sid}: order {rv[sid]['order']} (configured {ordered[sid]}; the stranger asked for {sorder})")
        check(rv[sid]["order"] == ordered[sid],
              f"{sid}: order {rv[sid]['order']}: the change of a participant without credentials was applied")
    if oid in rv:
        print(f"  {oid}: order {rv[oid]['order']} (configured {ordered[oid]}; the operator asked for {oorder})")
        check(rv[oid]["order"] == oorder, f"{oid}: order {rv[oid]['order']}: the operator's change to {oorder} was not applied")
    # The stranger's recording: none of the lab's streams, only what participants without
    # credentials said themselves (its own set-variant's request: the recorder did record).
    with open(f"{run_dir}/stranger.json") as f:
        rec = json.load(f)
    counts = {}
    for c in rec["channels"]:
        counts[c["topic"]] = counts.get(c["topic"], 0) + c["messages"]
    print(f"  stranger's recording: {rec['messages']} messages; per topic {counts}; problems {rec['problems']}")
    check(not rec["problems"], f"stranger's recording: {rec['problems']}")
    for topic in SECURED_STREAMS:
        check(counts.get(topic, 0) == 0, f"{topic}: {counts.get(topic)} samples reached the recorder without credentials")
    check(counts.get("derivlab/estimator_control", 0) >= 1,
          "the stranger's recording does not even hold its own set-variant's request: did it record at all?")


def events(d):
    out = []
    with open(f"{d}/events.log") as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                out.append(json.loads(line))
    return out


# The fields of a lockstep run that are a function of the seed and the configs alone (no wall
# clock: no latency, deadline misses, uptime or pub_time).
RESULT_FIELDS = ("received", "matched", "not_ready", "degraded", "sequence_gaps", "source_gaps",
                 "rmse", "delay_measured_s", "noise_std_measured", "error_std_aligned")
EVENT_FIELDS = ("source", "seq", "kind", "t_s", "step", "mode", "fault", "value", "code")


def result_events(d):
    """The experiment's events (plant, diagnosis, controller) in each source's order."""
    es = [{k: e.get(k) for k in EVENT_FIELDS} for e in events(d)
          if e.get("source") in ("plant", "controller", "diagnosis")]
    return sorted(es, key=lambda e: (e["source"], e["seq"]))


def pendulum(ref_dir, run_dir, lossy):
    ref, run = report(ref_dir), report(run_dir)
    # A backup switch (a primary estimate later than the controller's estimate_deadline_s of
    # wall time, a policy the lockstep loop does not pace) makes the rest another experiment:
    # the lab network's reliability timing repairs a loss within milliseconds, so it must not
    # happen at the loss rates tested.
    switch = [e for e in result_events(run_dir) if e["kind"] == "backup_switch"]
    if lossy and switch:
        print(f"  NOTE: the controller switched to its backup variants ({switch[0]}): an estimate was "
              "later than its wall-clock deadline")
    rv, nv = variants(ref), variants(run)
    check(set(rv) == set(nv), f"variants {sorted(nv)} instead of {sorted(rv)}")
    same = 0
    for vid in sorted(set(rv) & set(nv)):
        a, b = rv[vid], nv[vid]
        print_variant("loopback", a)
        print_variant("hosts", b)
        for k in RESULT_FIELDS:
            same += check(a[k] == b[k], f"{vid}.{k}: {b[k]!r} vs loopback {a[k]!r}")
    check(ref["truth"] == run["truth"], f"truth {run['truth']} vs loopback {ref['truth']}")
    ea, eb = result_events(ref_dir), result_events(run_dir)
    print(f"  {len(eb)} lab events (loopback {len(ea)}); {same} report fields compared equal")
    for e in eb:
        if e["kind"] in ("fault_report", "finished", "ended"):
            print(f"    {e}")
    check(len(ea) > 3, f"only {len(ea)} lab events heard on loopback")
    check(ea == eb, "lab events differ from loopback:\n    " + "\n    ".join(
        f"{x} | {y}" for x, y in zip(ea, eb) if x != y))
    print(f"  monitor estimate reader: {run['estimate_reader']}")


def pendulum_partition(run_dir):
    """The estimators' host cut off for 2 s while the pole is balanced: the controller notices
    the silent primary (its estimate deadline) and fails over to the backup variants, or stops
    safely when those are silent too; the plant and the controller end the experiment (the
    exit codes, no crash, are checked by the caller)."""
    es = result_events(run_dir)
    for e in es:
        if e["kind"] in ("backup_switch", "safe_stop", "ended"):
            print(f"    {e}")
    kinds = {(e["source"], e["kind"]) for e in es}
    check(("controller", "backup_switch") in kinds or ("controller", "safe_stop") in kinds,
          "the controller neither switched to its backup nor stopped safely during the partition")
    check(("controller", "ended") in kinds and ("plant", "ended") in kinds,
          f"the experiment did not end: {sorted(kinds)}")
    run = report(run_dir)
    for v in run["variants"]:
        print_variant("partition", v)


def main(argv):
    mode = argv[1]
    if mode == "chen":
        chen(argv[2], argv[3], lossy=False)
    elif mode == "chen-loss":
        chen(argv[2], argv[3], lossy=True)
    elif mode == "chen-partition":
        chen_partition(argv[2])
    elif mode == "chen-secure":
        chen_secure(argv[2], argv[3:5], argv[5], argv[6])
    elif mode == "pendulum":
        pendulum(argv[2], argv[3], lossy=False)
    elif mode == "pendulum-loss":
        pendulum(argv[2], argv[3], lossy=True)
    elif mode == "pendulum-partition":
        pendulum_partition(argv[2])
    else:
        sys.exit(f"netns_check.py: unknown mode {mode!r}")
    for f in failures:
        print(f"  FAILED: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
