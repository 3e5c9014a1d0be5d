#!/usr/bin/python3
"""Turns tests/load/compare.sh's raw results into docs/performance.md (tables, targets, plots)."""
import argparse
import json
import os
import re
import statistics
import subprocess

ap = argparse.ArgumentParser()
ap.add_argument("--raw", required=True)
ap.add_argument("--doc", required=True)
ap.add_argument("--duration", type=float, default=5)
args = ap.parse_args()
RAW = args.raw
DOC_DIR = os.path.dirname(os.path.abspath(args.doc))
IMG_DIR = os.path.join(DOC_DIR, "performance")
os.makedirs(IMG_DIR, exist_ok=True)


def load(name):
    path = os.path.join(RAW, name + ".json")
    try:
        with open(path) as f:
            text = f.read().strip()
        return json.loads(text) if text else None
    except (OSError, ValueError):
        return None


def lines(name):
    out = []
    try:
        with open(os.path.join(RAW, name + ".json")) as f:
            for line in f:
                line = line.strip()
                if line.startswith("{"):
                    try:
                        out.append(json.loads(line))
                    except ValueError:
                        pass
    except OSError:
        pass
    return out


def positive(x):
    """x, or None for the -1 that framegraph-load writes when it could not measure."""
    return x if isinstance(x, (int, float)) and x > 0 else None


def fmt(x, digits=1):
    if x is None:
        return "n/a"
    if isinstance(x, int):
        return f"{x:,}"
    return f"{x:,.{digits}f}"


# ---- ddsperf ------------------------------------------------------------------------------
# Per-second lines: "... size 12 mean 18.0us min 10.6us 50% 11.8us 90% 16.2us 99% 28.0us max 6674us cnt 27146".
def parse_ddsperf(path):
    rows = []
    try:
        with open(path) as f:
            for line in f:
                m = re.search(r"50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max ([\d.]+)us cnt (\d+)", line)
                if m:
                    rows.append(tuple(float(v) for v in m.groups()))
    except OSError:
        return None
    rows = rows[1:] if len(rows) > 2 else rows  # the first interval includes discovery
    if not rows:
        return None
    # Cyclone prints per-interval percentiles only; a run's figure is the median of the
    # per-interval p50 / p90 / p99, and the mean of its round trips per second.
    # ddsperf prints HALF the round trip (ddsperf.c, process_pong: `(tnow -
    # source_timestamp) / 2`); its round trips/s confirm it (one ping outstanding at ~31k/s is
    # a ~32 us cycle while it prints p50 ~15 us). Round trips are compared with round trips.
    printed_p50 = statistics.median([r[0] for r in rows])
    printed_p99 = statistics.median([r[2] for r in rows])
    return {"printed_p50": printed_p50, "printed_p99": printed_p99, "p50": 2 * printed_p50,
            "p90": 2 * statistics.median([r[1] for r in rows]), "p99": 2 * printed_p99,
            "rt_s": sum(r[4] for r in rows) / len(rows), "intervals": len(rows)}


# compare.sh measures the targets in rounds; files of round k end in _rK.json / _rK.txt.
ROUND_IDS = sorted({int(m.group(1)) for m in (re.search(r"_r(\d+)\.(json|txt)$", p) for p in os.listdir(RAW)) if m})
# One parse per round (ddsperf runs at the start of each); the figures used are the medians over
# the rounds.
dds_by_round = [parse_ddsperf(os.path.join(RAW, f"ddsperf_ping_r{k}.txt")) for k in ROUND_IDS]
dds_rounds = [d for d in dds_by_round if d]
dds = {"p50": None, "p90": None, "p99": None, "rt_s": None, "intervals": 0, "printed_p50": None, "printed_p99": None}
if dds_rounds:
    for k in ("p50", "p90", "p99", "rt_s", "printed_p50", "printed_p99"):
        dds[k] = statistics.median([d[k] for d in dds_rounds])
    dds["intervals"] = sum(d["intervals"] for d in dds_rounds)

# ---- framegraph-load sweeps ---------------------------------------------------------------
CLIENTS = [1, 4, 16, 64]
sweep = {mix: {n: load(f"load_{mix}_{n}") for n in CLIENTS} for mix in ("lookup", "mixed")}


def lat(r, k):
    return r["latency_us"][k] if r else None


def rps(r):
    return r["throughput_rps"] if r else None


# Plot data and PNGs.
for mix in ("lookup", "mixed"):
    with open(os.path.join(RAW, f"plot_{mix}.dat"), "w") as f:
        for n in CLIENTS:
            r = sweep[mix][n]
            if r:
                f.write(f"{n} {lat(r,'p50')} {lat(r,'p90')} {lat(r,'p99')} {lat(r,'p999')} {rps(r)}\n")
gp = f"""
set terminal pngcairo size 900,520 font 'sans,10'
set logscale x 2
set xtics (1,4,16,64)
set grid
set key left top
set xlabel 'concurrent clients (one process and DDS participant each)'
set output '{IMG_DIR}/latency_vs_clients.png'
set title 'framegraph lookup round-trip latency vs clients (loopback, 2 cores)'
set ylabel 'latency [us]'
set logscale y
plot '{RAW}/plot_lookup.dat' u 1:2 w lp lw 2 t 'lookup p50', \
     '' u 1:4 w lp lw 2 t 'lookup p99', \
     '' u 1:5 w lp lw 1 t 'lookup p99.9', \
     '{RAW}/plot_mixed.dat' u 1:2 w lp dt 2 lw 2 t 'mixed p50', \
     '' u 1:4 w lp dt 2 lw 2 t 'mixed p99', \
     {dds['p50'] or 'NaN'} w l lc rgb 'gray' t 'ddsperf round trip p50', \
     {dds['p99'] or 'NaN'} w l lc rgb 'gray' dt 3 t 'ddsperf round trip p99'
unset logscale y
set output '{IMG_DIR}/throughput_vs_clients.png'
set title 'framegraph aggregate throughput vs clients'
set ylabel 'requests / s'
set yrange [0:*]
plot '{RAW}/plot_lookup.dat' u 1:6 w lp lw 2 t 'lookup', \
     '{RAW}/plot_mixed.dat' u 1:6 w lp lw 2 t 'mixed', \
     {dds['rt_s'] or 'NaN'} w l lc rgb 'gray' t 'ddsperf round trips/s (one pair)'
"""
plots_ok = subprocess.run(["gnuplot"], input=gp, text=True, capture_output=True).returncode == 0

# ---- bench --------------------------------------------------------------------------------
bench = {}
b = load("bench")
if b:
    for x in b.get("benchmarks", []):
        # With repetitions (compare.sh), the median of each; a single run's entry otherwise.
        if x.get("run_type") == "aggregate":
            if x.get("aggregate_name") == "median":
                bench[x["run_name"]] = x
        else:
            bench.setdefault(x["name"], x)

# ---- consumers ----------------------------------------------------------------------------
cons_tf2 = lines("consumers_tf2")
cons_fg = lines("consumers_framegraph")
pub_tf2 = load("consumers_tf2_publisher")
pub_fg = load("consumers_framegraph_publisher")
# Whole process (start-up and discovery included) and the measured window only.
tf2_cpu = sum(c.get("process_cpu_s", 0) for c in cons_tf2) if cons_tf2 else None
fg_cpu = sum(c["load_cpu_s"]["process_total"] for c in cons_fg) if cons_fg else None
tf2_cpu_run = sum(c.get("cpu_s", 0) for c in cons_tf2) if cons_tf2 else None
fg_cpu_run = sum(c["load_cpu_s"]["self"] for c in cons_fg) if cons_fg else None
fg_server_cpu = pub_fg["server"]["cpu_s_during_run"] if pub_fg else None

ingest = load("ingest_16")
scale10 = load("scale_dds_10")
scale10k = load("scale_dds_10000")
scale_lookup = {impl: {f: load(f"scale_lookup_{impl}_{f}") for f in (10, 100, 1000, 10000)} for impl in ("framegraph", "tf2")}
mem = {impl: load(f"memory_{impl}") for impl in ("framegraph", "tf2")}

# ---- targets ------------------------------------------------------------------------------
targets = []


def target(name, value, limit, ok, detail):
    targets.append((name, value, limit, "met" if ok else ("MISSED" if ok is False else "n/a"), detail))


# ---- client models: rounds of 1 / 16 / 64 clients, summarised by medians --------------------
MODELS = (("processes", "processes, blocking calls"), ("threads", "threads of one process, blocking calls"),
          ("pipelined", "processes, callbacks, 4 in flight"),
          ("threads_pipelined", "threads of one process, callbacks, 4 in flight"),
          ("pinned", "threads, server on core 1, clients on core 0"))


def summarise(runs):
    """Medians over a configuration's rounds (each metric on its own), counts summed."""
    runs = [r for r in runs if r]
    if not runs:
        return None

    def med(f):
        values = [v for v in (f(r) for r in runs) if v is not None]
        return statistics.median(values) if values else None

    return {"rps": med(rps), "rps_all": [rps(r) for r in runs],
            "p50": med(lambda r: lat(r, "p50")), "p99": med(lambda r: lat(r, "p99")),
            "busy": med(lambda r: positive(r.get("machine", {}).get("busy_cores"))),
            "cpu": med(lambda r: positive(r.get("machine", {}).get("cpu_us_per_request"))),
            "wrong": sum(r["wrong"] for r in runs), "errors": sum(r["errors"] for r in runs),
            "timeouts": sum(r["timeouts"] for r in runs)}


# raw_rounds[model][clients][i]: the run of round ROUND_IDS[i] (None if it failed).
raw_rounds = {suffix: {n: [load(f"load_lookup_{n}_{suffix}_r{k}") for k in ROUND_IDS] for n in (1, 16, 64)}
              for suffix, _ in MODELS}
model_runs = {suffix: {n: summarise(raw_rounds[suffix][n]) for n in (1, 16, 64)} for suffix, _ in MODELS}


def spread(m):
    return " / ".join(f"{v:,.0f}" for v in m["rps_all"])


dds_spread = " / ".join(f"{d['rt_s']:,.0f}" for d in dds_rounds)


def per_round(f):
    """f(i) for every round i where it can be computed; the judged figure is their median."""
    values = []
    for i in range(len(ROUND_IDS)):
        try:
            v = f(i)
        except (TypeError, ZeroDivisionError, KeyError):
            v = None
        if v is not None:
            values.append(v)
    return values


def ratio_target(name, values, limit_text, ok, detail):
    if not values:
        return
    r = statistics.median(values)
    target(name, f"{r:.2f}x", limit_text, ok(r), f"per round {' / '.join(f'{v:.2f}' for v in values)}; {detail}")


# Every ratio is taken within a round (configurations minutes apart can fall in different speed
# phases of this VM), and the median over the rounds is judged.
one = model_runs["processes"][1]
if one and dds["p50"]:
    for k, limit in (("p50", 1.3), ("p99", 3.0)):
        ratio_target(f"1-client lookup {k} / ddsperf round-trip {k}",
                     per_round(lambda i: lat(raw_rounds["processes"][1][i], k) / dds_by_round[i][k]),
                     f"<= {limit:g}x", lambda r: r <= limit,
                     f"medians {one[k]:.1f} vs {dds[k]:.1f} us (ddsperf prints {dds['printed_' + k]:.1f}, "
                     f"half its round trip)")
# The same single client built as ddsperf's ping is (each completion sends the next request from
# Cyclone's receive thread): its ratio shows how much of the blocking client's is the hand-off to
# the blocked caller, which ddsperf's listener-mode ping does not have. Reported beside the
# blocking client's, never instead of it.
chain_rounds = [load(f"load_lookup_1_chain_r{k}") for k in ROUND_IDS]
chain = summarise(chain_rounds)
if chain and dds["p50"]:
    for k, limit in (("p50", 1.3), ("p99", 3.0)):
        ratio_target(f"1-client lookup {k}, callback chain (one in flight, ddsperf's structure) / ddsperf round-trip {k}",
                     per_round(lambda i: lat(chain_rounds[i], k) / dds_by_round[i][k]),
                     f"<= {limit:g}x", lambda r: r <= limit,
                     f"medians {chain[k]:.1f} vs {dds[k]:.1f} us; not the judged 1-client figure (the blocking "
                     f"client's, above): the difference is the blocking call's hand-off")
# "The 1-client throughput" is one client with one request in flight: a ping-pong pair, like
# ddsperf's. In each round the best single blocking client (whichever blocking model made it) is
# the baseline for every model's 16 clients, so a model with a slow single client is not
# flattered by it, and a pipelined model is judged against the ping-pong pair it is meant to beat
# ("concurrency and pipelining should beat a single ping-pong pair"). The same-model ratio is in
# the detail column.
BLOCKING = [suffix for suffix, label in MODELS if "callbacks" not in label]


def best_single_rps(i):
    values = [rps(raw_rounds[s][1][i]) for s in BLOCKING if raw_rounds[s][1][i]]
    return max(values) if values else None


best_singles = per_round(best_single_rps)
best_single = {"rps": statistics.median(best_singles)} if best_singles else None
for suffix, label in MODELS:
    m1, m16, m64 = (model_runs[suffix][n] for n in (1, 16, 64))
    runs = raw_rounds[suffix]
    if best_single and m16:
        same = per_round(lambda i: rps(runs[16][i]) / rps(runs[1][i]))
        same_text = f"; same model's own 16 / 1: {statistics.median(same):.2f}x" if same else ""
        ratio_target(f"16 clients / 1 blocking client throughput ({label})",
                     per_round(lambda i: rps(runs[16][i]) / best_single_rps(i)), ">= 2x", lambda r: r >= 2.0,
                     f"medians {m16['rps']:,.0f} vs {best_single['rps']:,.0f} req/s{same_text}")
    if m16 and dds["rt_s"]:
        ratio_target(f"16 clients / ddsperf round trips/s ({label})",
                     per_round(lambda i: rps(runs[16][i]) / dds_by_round[i]["rt_s"]), ">= 1.0x", lambda r: r >= 1.0,
                     f"medians {m16['rps']:,.0f} vs {dds['rt_s']:,.0f}")
    if m64 and m16:
        ratio_target(f"64 / 16 clients throughput ({label})",
                     per_round(lambda i: rps(runs[64][i]) / rps(runs[16][i])), ">= 0.8x", lambda r: r >= 0.8,
                     f"medians {m64['rps']:,.0f} vs {m16['rps']:,.0f} req/s")
if ingest:
    srv = ingest["server"]
    rate = ingest["publisher"].get("transforms_per_s") or ingest["publisher"]["transforms_sent"] / max(ingest["duration_s"], 1e-9)
    ok = srv["lost_samples"] == 0 and srv["dropped_samples"] == 0 and rate >= 95000 and ingest["wrong"] == 0
    target("ingest 100k transforms/s, 16 clients querying, zero loss", f"{rate:,.0f}/s, lost {srv['lost_samples']}, dropped {srv['dropped_samples']}",
           "100k/s, 0 lost", ok, f"sent {ingest['publisher']['transforms_sent']:,}, received {srv['transforms_received']:,}")
if scale10 and scale10k:
    r = lat(scale10k, "p50") / lat(scale10, "p50")
    target("lookup p50, 10,000 vs 10 frames (DDS)", f"{r:.2f}x", "~1x (independent)", r <= 1.3, f"{lat(scale10k,'p50'):.1f} vs {lat(scale10,'p50'):.1f} us")
if mem["framegraph"] and mem["tf2"]:
    a, b2 = mem["framegraph"]["bytes_per_frame"], mem["tf2"]["bytes_per_frame"]
    target("memory per frame (10 s at 100 Hz), framegraph / tf2", f"{a/b2:.2f}x", "<= 1x", a <= b2, f"{a:,.0f} vs {b2:,.0f} bytes")
if tf2_cpu and fg_cpu:
    r = tf2_cpu / fg_cpu
    target("16 consumers' CPU, tf2 model / framegraph model (whole processes)", f"{r:.1f}x", ">= 5x", r >= 5, f"{tf2_cpu:.2f} vs {fg_cpu:.2f} CPU s")
if tf2_cpu_run and fg_cpu_run:
    r = tf2_cpu_run / fg_cpu_run
    target("16 consumers' CPU, tf2 / framegraph (steady state, start-up excluded)", f"{r:.1f}x", ">= 5x", r >= 5, f"{tf2_cpu_run:.2f} vs {fg_cpu_run:.2f} CPU s")


# ---- write --------------------------------------------------------------------------------
def read(name):
    try:
        with open(os.path.join(RAW, name)) as f:
            return f.read()
    except OSError:
        return ""


machine = read("machine.txt")
commands = read("commands.txt")
out = []
w = out.append
w("# framegraph performance\n")
w("Generated by `tests/load/compare.sh` (raw JSON in `build/perf/`), every figure from **one run** on the machine below, "
  "so ratios compare like with like. The VM has 2 cores shared with other work: absolute numbers move by "
  "tens of percent between runs; the ratios are what the targets are about.\n")
w("## Targets\n")
w("| target | measured | limit | verdict | detail |\n|---|---|---|---|---|")
for t in targets:
    w(f"| {t[0]} | {t[1]} | {t[2]} | **{t[3]}** | {t[4]} |")
w("")
if best_single:
    w("The 16 / 1 targets divide each model's 16-client rate by the best single blocking client of the same round "
      "(one request in flight, a ping-pong pair like ddsperf's; whichever blocking model made it). A model whose own "
      "single client is slower is not flattered by it, and the pipelined models are held to the pair they are meant "
      "to beat. Each model's own 16 / 1 ratio is in the detail column.\n")
if ROUND_IDS:
    w(f"compare.sh measures the targets in {len(ROUND_IDS)} rounds; each round runs ddsperf and then every model at "
      f"1, 16 and 64 clients back to back. Every ratio is taken within a round and the table gives the median over "
      f"the rounds (each round's ratio in the detail column): this VM's speed moves in phases lasting minutes, and "
      f"one run per configuration could set a slow 64 against a fast 16.\n")
w("## Raw DDS round trip (the floor)\n")
w(f"`ddsperf ping` / `ddsperf pong`, one pair, listener mode, same loopback XML: round trip p50 **{fmt(dds['p50'])} us**, "
  f"p90 {fmt(dds['p90'])} us, p99 **{fmt(dds['p99'])} us**, **{fmt(dds['rt_s'], 0)} round trips/s** "
  f"(medians over {len(dds_rounds)} rounds of the median of each round's one-second intervals after the first, "
  f"{dds['intervals']} intervals in all; ddsperf prints per-interval percentiles only). Round trips/s per round: "
  f"{dds_spread}.\n")
w("ddsperf prints **half** the round trip as its latency (`ddsperf.c`, `process_pong`: `(tnow - source_timestamp) / 2`), "
  "here p50 " + fmt(dds.get('printed_p50')) + " us; the figures above are twice that. Its round-trip rate confirms it: "
  "with one ping outstanding, " + fmt(dds['rt_s'], 0) + " round trips/s is a " +
  (fmt(1e6 / dds['rt_s']) if dds['rt_s'] else "n/a") + " us cycle.\n")
w("## framegraph-load: latency and throughput vs clients\n")
w("Each client is its own process and DDS participant, closed loop (next request when the reply is in), "
  "background publisher 100 frames at 100 Hz, every reply checked against the analytic trajectory.\n")
for mix in ("lookup", "mixed"):
    w(f"### mix `{mix}`\n")
    w("| clients | requests | ok | wrong | errors | timeouts | req/s | p50 us | p90 us | p99 us | p99.9 us | max us | server CPU s | server peak RSS MB |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in CLIENTS:
        r = sweep[mix][n]
        if not r:
            w(f"| {n} | (run failed) |||||||||||||")
            continue
        L = r["latency_us"]
        w(f"| {n} | {r['requests']:,} | {r['ok']:,} | {r['wrong']} | {r['errors']} | {r['timeouts']} | {r['throughput_rps']:,.0f} | "
          f"{L['p50']:.1f} | {L['p90']:.1f} | {L['p99']:.1f} | {L['p999']:.1f} | {L['max']:.0f} | {r['server']['cpu_s_during_run']:.2f} | "
          f"{r['server']['peak_rss_kb']/1024:.1f} |")
    w("")
if plots_ok:
    w("![latency vs clients](performance/latency_vs_clients.png)\n")
    w("![throughput vs clients](performance/throughput_vs_clients.png)\n")
w("### Client models: what each request costs the machine\n")
w("The same lookups, the same server, five ways of being a client. *Busy cores* is every process on the machine "
  "(server, clients, publisher) from /proc/stat over the middle of the run; CPU per request is busy cores / req/s. "
  "On 2 cores, a rate of R req/s needs at most 2 / R seconds of CPU per request: 16 clients at twice one client's "
  "rate needs 1 / (one client's req/s).\n")
w("Medians over the rounds; *req/s per round* lists each round's rate.\n")
w("| model | clients | req/s | req/s per round | p50 us | p99 us | busy cores | CPU us per request | wrong / errors / timeouts |")
w("|---|---|---|---|---|---|---|---|---|")
for suffix, label in MODELS:
    for n in (1, 16, 64):
        r = model_runs[suffix][n]
        if not r:
            w(f"| {label} | {n} | (run failed) |||||||")
            continue
        w(f"| {label} | {n} | {r['rps']:,.0f} | {spread(r)} | {fmt(r['p50'])} | {fmt(r['p99'])} | "
          f"{fmt(r['busy'], 2)} | {fmt(r['cpu'])} | {r['wrong']} / {r['errors']} / {r['timeouts']} |")
w("")
if chain:
    w(f"The single client built as ddsperf's ping is (callback API, one request in flight: each completion sends the "
      f"next request from Cyclone's receive thread), in the same rounds: {chain['rps']:,.0f} req/s (per round "
      f"{spread(chain)}), p50 {fmt(chain['p50'])} us, p99 {fmt(chain['p99'])} us, {fmt(chain['busy'], 2)} busy cores, "
      f"wrong / errors / timeouts {chain['wrong']} / {chain['errors']} / {chain['timeouts']}. The blocking client "
      f"(processes, 1 client, above) answers the same lookups through one more hand-off: the reply lands on the "
      f"receive thread and the caller's thread sends the next request.\n")
r = load("load_batch_4")
if r:
    w(f"Batches (one run, processes, blocking calls, 4 clients, 16 lookups per request): {r['throughput_rps']:,.0f} "
      f"batches/s = **{r['ops_per_s']:,.0f} lookups/s**, p50 {r['latency_us']['p50']:.1f} us, p99 "
      f"{r['latency_us']['p99']:.1f} us, {fmt(positive(r.get('machine', {}).get('cpu_us_per_request')))} CPU us per batch, "
      f"wrong / errors / timeouts {r['wrong']} / {r['errors']} / {r['timeouts']}.\n")
w("## In-process: framegraph core vs tf2::BufferCore (framegraph-bench)\n")
if bench:
    w("| benchmark | framegraph ns | tf2 ns | tf2 / framegraph |\n|---|---|---|---|")
    for k in ("Lookup_Chain10_Interpolated", "Lookup_Chain10_Latest", "Insert", "Lookup_Chain10_1Reader", "Lookup_Chain10_2Readers"):
        a = bench.get("BM_" + k) or bench.get("BM_" + k + "/real_time")
        b2 = bench.get("BM_Tf2_" + k) or bench.get("BM_Tf2_" + k + "/real_time")
        if a and b2:
            w(f"| {k} | {a['real_time']:.0f} | {b2['real_time']:.0f} | {b2['real_time']/a['real_time']:.2f}x |")
    w("")
w("## Per-client cost: 16 consumers while 1000 frames are published at 100 Hz (100k transforms/s)\n")
w("The publisher uses tf2_ros's broadcaster QoS (RELIABLE, KEEP_LAST 100). ")
w("tf2's model: 16 `framegraph-tf2-listener` processes, each subscribed to all of `framegraph/tf` and inserting "
  "into its own ROS 1 `tf2::BufferCore`, plus a local lookup at 10 Hz. framegraph's model: 16 `framegraph-load` "
  "processes each doing one checked lookup at 10 Hz against the service. CPU is each consumer process's whole "
  "life (getrusage at exit, including DDS start-up and discovery).\n")
w("| model | consumers | total CPU s, whole processes | total CPU s, measured window | per consumer (window) | transforms received per consumer | requests ok / wrong |")
w("|---|---|---|---|---|---|---|")
if cons_tf2:
    recv = statistics.mean(c["transforms"] for c in cons_tf2)
    w(f"| tf2 (own buffer each) | {len(cons_tf2)} | **{tf2_cpu:.2f}** | {tf2_cpu_run:.2f} | {tf2_cpu_run/len(cons_tf2):.3f} | {recv:,.0f} | n/a |")
if cons_fg:
    okk = sum(c["ok"] for c in cons_fg)
    wr = sum(c["wrong"] for c in cons_fg)
    w(f"| framegraph (query the service) | {len(cons_fg)} | **{fg_cpu:.2f}** | {fg_cpu_run:.2f} | {fg_cpu_run/len(cons_fg):.3f} | 0 | {okk:,} / {wr} |")
w("")
if pub_tf2 and pub_fg:
    w(f"Published during the tf2 run: {pub_tf2['publisher']['transforms_sent']:,} transforms; during the framegraph run: "
      f"{pub_fg['publisher']['transforms_sent']:,}. The framegraphd that serves the framegraph consumers used "
      f"{fg_server_cpu:.2f} CPU s over that run (ingest of all 100k/s included); consumers + server = "
      f"{(fg_cpu or 0) + (fg_server_cpu or 0):.2f} CPU s.\n")
w("## Ingest: 100,000 transforms/s while 16 clients query\n")
if ingest:
    s = ingest["server"]
    w("| sent | received by the server | dropped | lost | publisher late ticks | client requests ok / wrong / errors / timeouts | lookup p50 / p99 us | server CPU s | server peak RSS MB |")
    w("|---|---|---|---|---|---|---|---|---|")
    w(f"| {ingest['publisher']['transforms_sent']:,} in {ingest['publisher']['samples']:,} samples ({ingest['publisher'].get('transforms_per_s', 0):,.0f}/s over {ingest['publisher'].get('active_s', 0):.1f} s) | {s['transforms_received']:,} | {s['dropped_samples']} | "
      f"{s['lost_samples']} | {ingest['publisher']['late_ticks']} | {ingest['ok']:,} / {ingest['wrong']} / {ingest['errors']} / {ingest['timeouts']} | "
      f"{ingest['latency_us']['p50']:.1f} / {ingest['latency_us']['p99']:.1f} | {s['cpu_s_during_run']:.2f} | {s['peak_rss_kb']/1024:.1f} |")
    w("")
    w("Every publisher sample is accounted for: after the publisher stops, the load generator polls the server's "
      "`transforms_total` until it equals what was sent (lost = sent − received − dropped).\n")
w("## Scale\n")
w("### Lookup cost vs number of frames\n")
w("Interpolated lookups between random frames; the frames hang in chains of 4 under `world`, so each lookup walks at most 8 edges whatever the frame count.\n")
w("| frames | framegraph in-process ns | tf2 in-process ns |\n|---|---|---|")
for f in (10, 100, 1000, 10000):
    a = scale_lookup["framegraph"][f]
    b2 = scale_lookup["tf2"][f]
    w(f"| {f:,} | {fmt(a and a['ns_per_lookup'])} | {fmt(b2 and b2['ns_per_lookup'])} |")
w("")
if scale10 and scale10k:
    w(f"Over DDS, one client, `lookup-interp`: 10 frames p50 {lat(scale10,'p50'):.1f} us / p99 {lat(scale10,'p99'):.1f} us; "
      f"10,000 frames p50 {lat(scale10k,'p50'):.1f} us / p99 {lat(scale10k,'p99'):.1f} us "
      f"(server peak RSS {scale10k['server']['peak_rss_kb']/1024:.1f} MB, {scale10k['wrong']} wrong).\n")
w("### Memory per frame, 10 s of history at 100 Hz\n")
w("| implementation | frames | samples per frame | RSS growth | bytes per frame | bytes per sample |\n|---|---|---|---|---|---|")
for impl in ("framegraph", "tf2"):
    m = mem[impl]
    if m:
        w(f"| {impl} | {m['frames']:,} | {m['samples_per_frame']:,} | {m['rss_delta_kb']/1024:.1f} MB | {m['bytes_per_frame']:,.0f} | {m['bytes_per_sample']:.1f} |")
w("")
notes = ""
try:
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "perf_notes.md")) as f:
        notes = f.read()
except OSError:
    pass
if notes:
    w(notes)
w("## Machine\n")
w("```\n" + machine.strip() + "\n```\n")
w("## Exact commands\n")
w("With `CYCLONEDDS_URI=file://$PWD/tests/load/loopback.xml` (loopback only, multicast off, MaxAutoParticipantIndex 160):\n")
w("```\n" + commands.strip() + "\n```\n")
with open(args.doc, "w") as f:
    f.write("\n".join(out) + "\n")
print(f"wrote {args.doc}")
for t in targets:
    print(" | ".join(t))
