#!/usr/bin/python3
"""A short Chen A/B lab with Prometheus /metrics on (`derivlab lab up --metrics BASE`): every
service's endpoint is scraped over plain HTTP, the text exposition format parsed, and the counters
checked against the monitor's report.json, `derivlab lab status --json` and each other.
`derivlab lab status` itself: exit 0 while every service is alive, exit 1 on a domain with none.

usage: metrics_lab_test.py BIN_DIR SOURCE_DIR   (DDS domains 84 and 188)
"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

BIN, SRC = sys.argv[1], sys.argv[2]
DERIVLAB = os.path.join(BIN, "derivlab")
DOMAIN, EMPTY_DOMAIN = "84", "188"  # 188: no test runs a service there
SERVICES = ["monitor", "est-m1", "est-m2", "plant"]  # start order = port order
SETTLING = {"derivlab_samples_in_total", "derivlab_samples_out_total", "derivlab_samples_rejected_total",
            "derivlab_estimates_published_total", "derivlab_estimates_received_total",
            "derivlab_estimator_cost_seconds_count", "derivlab_hop_latency_seconds_count"}
LINE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(.*)\})? (\S+)$')
LABEL = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"')


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def parse(text):
    """Text exposition format -> {(name, frozenset(labels)): value}; checks # TYPE lines."""
    out, types = {}, {}
    for line in text.splitlines():
        if not line:
            continue
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(" ", 3)
            types[name] = kind
            continue
        if line.startswith("#"):
            continue
        m = LINE.match(line)
        if not m:
            fail("not a sample line of the text format: %r" % line)
        labels = frozenset(LABEL.findall(m.group(3) or ""))
        out[(m.group(1), labels)] = float(m.group(4))
    return out, types


def get(samples, name, **labels):
    want = set(labels.items())
    hits = [v for (n, ls), v in samples.items() if n == name and want <= set(ls)]
    if len(hits) != 1:
        fail("%d samples of %s%s (want 1)" % (len(hits), name, labels))
    return hits[0]


def scrape(port):
    with urllib.request.urlopen("http://127.0.0.1:%d/metrics" % port, timeout=10) as r:
        if not r.headers.get("Content-Type", "").startswith("text/plain"):
            fail("port %d: content type %s" % (port, r.headers.get("Content-Type")))
        return r.read().decode()


def free_base(n):
    """A port p with p..p+n-1 all free on loopback now."""
    for _ in range(50):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        base = s.getsockname()[1]
        s.close()
        if base + n > 65535:
            continue
        ok = True
        for p in range(base, base + n):
            t = socket.socket()
            try:
                t.bind(("127.0.0.1", p))
            except OSError:
                ok = False
            t.close()
        if ok:
            return base
    fail("no %d consecutive free ports" % n)


def status(domain, *flags):
    r = subprocess.run([DERIVLAB, "lab", "status", "--domain", domain, *flags],
                       capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout, r.stderr


def main():
    env = dict(os.environ, DERIVLAB_DOMAIN=DOMAIN)
    os.environ.pop("DERIVLAB_METRICS_PORT", None)
    work = tempfile.mkdtemp(prefix="derivlab-metrics-test-")
    cfg = os.path.join(SRC, "deploy", "config")
    with open(os.path.join(cfg, "monitor-chen.textproto")) as f:
        monitor_cfg = f.read() + "\nplots: false\nprint_table: false\n"
    with open(os.path.join(work, "monitor.textproto"), "w") as f:
        f.write(monitor_cfg)
    # The plant waits for both estimators' readers, then streams 3 s and exits; the others run
    # until the lab is stopped, so that their counters are final while they still serve.
    with open(os.path.join(cfg, "plant-chen.textproto")) as f:
        plant_cfg = f.read() + "\nwait_for_subscribers: 2\nstart_timeout_s: 120\n"
    with open(os.path.join(work, "plant.textproto"), "w") as f:
        f.write(plant_cfg)
    lab = os.path.join(work, "lab.textproto")
    with open(lab, "w") as f:
        f.write('description: "metrics test"\ngrace_s: 20\n'
                'process { name: "monitor" executable: "derivlab-monitor" config: "monitor.textproto" }\n'
                'process { name: "est-m1" executable: "derivlab-estimator" config: "%s/estimator-chen-m1.textproto" }\n'
                'process { name: "est-m2" executable: "derivlab-estimator" config: "%s/estimator-chen-m2.textproto" }\n'
                'process { name: "plant" executable: "derivlab-plant" config: "plant.textproto" '
                'args: ["--duration", "3"] start_delay_s: 1 }\n' % (cfg, cfg))
    base = free_base(len(SERVICES))
    out_dir = os.path.join(work, "out")
    log = open(os.path.join(work, "lab.log"), "w+")
    up = subprocess.Popen([DERIVLAB, "lab", "up", lab, "--out", out_dir, "--metrics", str(base)],
                          env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        run(up, base, log, out_dir)
    except SystemExit:
        log.seek(0)
        print(log.read()[-6000:])
        print("work folder kept: " + work)
        raise
    finally:
        # The launcher stops its children (each in a process group of its own) on SIGTERM;
        # any it left behind are killed by the pids it printed.
        if up.poll() is None:
            up.send_signal(signal.SIGTERM)
            try:
                up.wait(timeout=60)
            except subprocess.TimeoutExpired:
                up.kill()
        log.seek(0)
        for pid in re.findall(r"started \S+ \(pid (\d+)\)", log.read()):
            try:
                with open("/proc/%s/cmdline" % pid, "rb") as f:
                    if b"derivlab-" in f.read():
                        os.kill(int(pid), signal.SIGKILL)
            except (FileNotFoundError, ProcessLookupError):
                pass
    log.close()
    shutil.rmtree(work, ignore_errors=True)  # kept when the test fails
    print("PASS")


def wait_for(what, fn, timeout_s=180):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        v = fn()
        if v:
            return v
        time.sleep(0.3)
    fail("timed out waiting for " + what)


def run(up, base, log, out_dir):
    ports = {name: base + i for i, name in enumerate(SERVICES)}

    def printed_ports():
        log.flush()
        with open(log.name) as f:
            text = f.read()
        return all("metrics: %s http://127.0.0.1:%d/metrics" % (n, p) in text for n, p in ports.items())
    wait_for("lab up to print the metrics ports", printed_ports, 60)

    def plant_streaming():
        try:
            s, _ = parse(scrape(ports["plant"]))
            return get(s, "derivlab_samples_out_total") > 0 and s
        except (urllib.error.URLError, ConnectionError):
            return None
    plant_mid = wait_for("the plant's /metrics to show samples out", plant_streaming)
    plant_out_mid = get(plant_mid, "derivlab_samples_out_total")

    # While the plant streams (it may stop during the 3 s of listening: then it is "stopping",
    # lost): the exit code says whether any is lost.
    code, text, err = status(DOMAIN, "--json", "--wait", "3")
    heard = {s["service"]: s for s in json.loads(text)}
    if not all(heard.get(n, {}).get("alive") for n in ("monitor", "est-m1", "est-m2")) or \
            code != (0 if all(s["alive"] for s in heard.values()) else 1):
        fail("lab status while running: exit %d, %s, stderr %s" % (code, text, err))

    # The plant ends after its 3 s; then the counters settle (health period 1 s).
    def plant_gone():
        try:
            scrape(ports["plant"])
            return False
        except (urllib.error.URLError, ConnectionError):
            return True
    wait_for("the plant to end", plant_gone)

    # The sample counters, that is (deadline misses go on counting the silence; uptime grows).
    def counts():
        all_ = {n: parse(scrape(ports[n]))[0] for n in SERVICES[:3]}
        return {n: {k: v for k, v in s.items() if k[0] in SETTLING} for n, s in all_.items()}, all_

    def settled():
        a = counts()[0]
        time.sleep(2.5)
        b, full = counts()
        return a == b and full
    final = wait_for("the counters to settle", settled)
    # The plant ended cleanly (its health instance unregistered): the rest are alive, exit 0.
    code, text, err = status(DOMAIN, "--json", "--wait", "3")
    heard = {s["service"]: s for s in json.loads(text)}
    if code != 0 or not {"monitor", "est-m1", "est-m2"} <= set(heard):
        fail("lab status after the plant's end: exit %d, %s, stderr %s" % (code, text, err))
    print("lab status:", status(DOMAIN, "--wait", "2")[1])

    types = parse(scrape(ports["monitor"]))[1]
    for name, kind in [("derivlab_samples_in_total", "counter"), ("derivlab_hop_latency_seconds", "histogram"),
                       ("derivlab_estimates_received_total", "counter"), ("derivlab_uptime_seconds", "gauge")]:
        if types.get(name) != kind:
            fail("monitor: # TYPE %s is %s, want %s" % (name, types.get(name), kind))

    for est, variant in [("est-m1", "m1"), ("est-m2", "m2")]:
        s = final[est]
        s_in = get(s, "derivlab_samples_in_total", service=est)
        s_out = get(s, "derivlab_samples_out_total", service=est)
        published = get(s, "derivlab_estimates_published_total", service=est, variant=variant)
        rejected = sum(v for (n, ls), v in s.items() if n == "derivlab_samples_rejected_total")
        cost_n = get(s, "derivlab_estimator_cost_seconds_count", service=est)
        if s_in < plant_out_mid:
            fail("%s: %d samples in, but the plant had already published %d" % (est, s_in, plant_out_mid))
        if published != s_out:
            fail("%s: variant %s published %d, samples out %d (its only variant)" % (est, variant, published, s_out))
        # Every measurement is fed to the variants unless refused before (envelope, sequence).
        if not s_in - rejected <= cost_n <= s_in:
            fail("%s: %d measurements costed, %d in, %d rejected" % (est, cost_n, s_in, rejected))
        h = heard.get(est)
        if h is None or h["samples_in"] != s_in or h["samples_out"] != s_out or h["rejected"] != rejected:
            fail("%s: lab status %s disagrees with /metrics in %d out %d rejected %d" % (est, h, s_in, s_out, rejected))
        mon = final["monitor"]
        received = get(mon, "derivlab_estimates_received_total", service="monitor", variant=variant)
        if not 0 < received <= published:
            fail("monitor received %d estimates of %s, %s published %d (lossless)" % (received, variant, est, published))
        lat_n = get(mon, "derivlab_hop_latency_seconds_count", variant=variant, hop="end_to_end")
        inf = get(mon, "derivlab_hop_latency_seconds_bucket", variant=variant, hop="end_to_end", le="+Inf")
        if lat_n != inf or not 0 < lat_n <= received:
            fail("monitor latency histogram of %s: count %d, +Inf bucket %d, received %d" % (variant, lat_n, inf, received))
        print("%s: in %d out %d rejected %d; monitor received %d, latency samples %d" % (
            est, s_in, s_out, rejected, received, lat_n))

    # A killed service is lost (its health stops; its instance goes once its lease ends). The
    # launcher then stops the lab: the monitor writes report.json, whose counts are the ones it
    # served.
    os.kill(heard["est-m2"]["pid"], signal.SIGKILL)
    code, text, err = status(DOMAIN, "--json", "--wait", "3", "--max-age", "2.5")
    after = {x["service"]: x for x in json.loads(text)}
    if code != 1 or after.get("est-m2", {}).get("alive"):
        fail("lab status after est-m2 was killed: exit %d, %s" % (code, text))
    # The last health of a stopping service keeps the totals its readers had (a few more misses
    # of the 50 ms deadline at most, not a number read from a destroyed reader).
    for x in after.values():
        before = heard.get(x["service"])
        if before and not before["deadline_missed"] <= x["deadline_missed"] <= before["deadline_missed"] + 10**6:
            fail("%s: deadline misses went from %d to %d" % (
                x["service"], before["deadline_missed"], x["deadline_missed"]))
    try:
        up.wait(timeout=120)
    except subprocess.TimeoutExpired:
        up.send_signal(signal.SIGINT)
        up.wait(timeout=120)
    with open(os.path.join(out_dir, "report.json")) as f:
        report = json.load(f)
    by_id = {v["id"]: v for v in report["variants"]}
    for variant in ["m1", "m2"]:
        received = get(final["monitor"], "derivlab_estimates_received_total", variant=variant)
        if by_id[variant]["received"] != received:
            fail("report.json: %s received %d, /metrics said %d" % (variant, by_id[variant]["received"], received))

    code, text, err = status(EMPTY_DOMAIN, "--wait", "1")
    if code != 1 or "no derivlab service" not in err:
        fail("lab status on an empty domain: exit %d, stderr %r" % (code, err))
    # A domain id DDS does not have is a usage error naming the flag, before any DDS traffic.
    code, text, err = status("233")
    if code != 2 or "--domain 233 is not a DDS domain id 0..232" not in err:
        fail("lab status --domain 233: exit %d, stderr %r" % (code, err))


main()
