#!/bin/bash
# Side-by-side performance report in ONE run (ratios are only fair within one run on this noisy
# 2-core VM): framegraph-load at 1/4/16/64 clients for lookup and mixed; rounds of the raw Cyclone
# DDS round trip (ddsperf ping/pong), one client built as ddsperf's ping is (callbacks, one in
# flight), and five client models at 1/16/64 clients; the in-process
# tf2 comparison (framegraph-bench); the per-client cost of 16 consumers (tf2 model vs framegraph
# model); the 100k transforms/s ingest test; scale and memory probes. Raw results go to $RAW
# (JSON lines); tests/load/report.py turns them into docs/performance.md with gnuplot PNGs.
#
#   tests/load/compare.sh            # from the repository root, after building build/
#   DURATION=3 ROUNDS=1 tests/load/compare.sh # shorter runs, one round of the client models
#
# Every participant is loopback-only (tests/load/loopback.xml, multicast off). Every run is
# bounded by its own --duration and by `timeout`; the whole script takes about 14 min (847-849 s
# measured with the defaults: DURATION=5, ROUNDS=5, MODEL_DURATION=3).
set -u
cd "$(dirname "$0")/../.."
ROOT=$PWD
BUILD=${BUILD:-$ROOT/build}
BIN=$BUILD/bin
D=${DURATION:-5}
RAW=${RAW:-$BUILD/perf}
DOC=${DOC:-$ROOT/docs/performance.md}
export CYCLONEDDS_URI=file://$ROOT/tests/load/loopback.xml
# DDS domains claimed like the tests' own (tests/testing/test_domain.sh), held until this script
# exits: a test suite or another report running beside this one never shares a domain with it.
source "$ROOT/tests/testing/test_domain.sh"
for v in DOM_DDSPERF DOM_LOAD DOM_CONSUMERS DOM_INGEST DOM_SCALE; do claim_test_domain "$v" || exit 1; done
mkdir -p "$RAW" "$(dirname "$DOC")"
rm -f "$RAW"/*.json "$RAW"/*.txt
LOG=$RAW/commands.txt
START=$(date +%s)

note() { echo "[compare $(($(date +%s) - START))s] $*" >&2; }
# run NAME CMD...: records the command, runs it bounded, keeps stdout in $RAW/NAME.json
run() {
  local name=$1; shift
  echo "$name: $*" | sed "s|$ROOT/||g" >>"$LOG"
  note "$name"
  timeout -k 5 300 "$@" >"$RAW/$name.json" 2>"$RAW/$name.err" || note "$name exited $?"
}

# ---- machine --------------------------------------------------------------------------------
{ lscpu; echo; uname -a; echo; date -u; echo; git -C "$ROOT" log -1 --format='commit %H %s'; echo;
  echo "load average: $(cat /proc/loadavg)"; } >"$RAW/machine.txt" 2>&1

# ---- 1. framegraph-load: 1/4/16/64 clients, lookup and mixed (the tables and plots) ----------
for mix in lookup mixed; do
  for n in 1 4 16 64; do
    run "load_${mix}_${n}" "$BIN/framegraph-load" --server spawn --domain "$DOM_LOAD" --clients "$n" --mix "$mix" \
      --frames 100 --publish-hz 100 --duration "$D" --json
  done
done
run "load_batch_4" "$BIN/framegraph-load" --server spawn --domain "$DOM_LOAD" --clients 4 --mix batch --batch-size 16 \
  --frames 100 --publish-hz 100 --duration "$D" --json

# ---- 2. the targets: ddsperf and five client models, in interleaved rounds --------------------
# This VM's speed moves in phases lasting minutes (the same configuration gives ~47k and ~72k
# req/s a few minutes apart), so one run per configuration can set a slow 64 against a fast 16.
# Each round runs ddsperf and then each model at 1, 16 and 64 clients back to back; report.py
# takes every ratio within a round and judges the median over the rounds. Models: separate
# processes with blocking calls; threads of one process with blocking calls (each client still
# its own participant); callbacks with 4 requests in flight, as processes and as threads;
# threads with the server pinned to a core of its own.
ROUNDS=${ROUNDS:-5}
MD=${MODEL_DURATION:-3}
model_args() {  # model_args MODEL: framegraph-load's client-model options
  case $1 in
    processes) echo "" ;;
    threads) echo "--client-mode threads" ;;
    pipelined) echo "--api callback --pipeline 4" ;;
    threads_pipelined) echo "--client-mode threads --api callback --pipeline 4" ;;
    pinned) echo "--client-mode threads --server-cpus 1 --client-cpus 0" ;;
  esac
}
echo "ddsperf_rR: CYCLONEDDS_URI=tests/load/loopback.xml ddsperf -i $DOM_DDSPERF pong & ddsperf -i $DOM_DDSPERF -D $((MD + 1)) ping" >>"$LOG"
for round in $(seq 1 "$ROUNDS"); do
  note "ddsperf round $round"
  ddsperf -i "$DOM_DDSPERF" pong >"$RAW/ddsperf_pong_r$round.txt" 2>&1 &
  PONG=$!
  timeout -k 5 60 ddsperf -i "$DOM_DDSPERF" -D $((MD + 1)) ping >"$RAW/ddsperf_ping_r$round.txt" 2>&1
  kill $PONG 2>/dev/null; wait $PONG 2>/dev/null
  # One client built as ddsperf's ping is: each reply's completion, on Cyclone's receive thread,
  # sends the next request (callback API, one in flight). The blocking client's figure (model
  # "processes" below) is the judged one; this one shows what the hand-off from the receive
  # thread to a blocked caller adds to it.
  run "load_lookup_1_chain_r$round" "$BIN/framegraph-load" --server spawn --domain "$DOM_LOAD" --clients 1 \
    --api callback --pipeline 1 --mix lookup --frames 100 --publish-hz 100 --duration "$MD" --json
  for model in processes threads pipelined threads_pipelined pinned; do
    for n in 1 16 64; do
      # shellcheck disable=SC2046  # model_args is a list of options
      run "load_lookup_${n}_${model}_r$round" "$BIN/framegraph-load" --server spawn --domain "$DOM_LOAD" --clients "$n" \
        $(model_args "$model") --mix lookup --frames 100 --publish-hz 100 --duration "$MD" --json
    done
  done
done

# ---- 3. in-process tf2 comparison -----------------------------------------------------------
# Repetitions in random order, and their medians: one pass of each benchmark after the other let a
# noisy phase of the machine land on one side only (framegraph 1.8x one run, tf2's 4.1x the next).
BENCH_ARGS=(--benchmark_min_time=0.2 --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true
  --benchmark_report_aggregates_only=true --benchmark_format=json)
echo "bench: framegraph-bench ${BENCH_ARGS[*]}" >>"$LOG"
note bench
timeout -k 5 180 "$BIN/framegraph-bench" "${BENCH_ARGS[@]}" \
  >"$RAW/bench.json" 2>"$RAW/bench.err" || note "bench exited $?"

# ---- 4. per-client cost: 16 consumers while 1000 frames are published at 100 Hz --------------
consumers() {  # consumers MODEL: 16 consumer processes for $CD s, their JSON lines in $RAW/consumers_MODEL.json
  local model=$1 pids=() i
  local T0=$(( ($(date +%s) + 3) * 1000000000 ))
  local CD=$((D * 2))
  # tf2_ros's broadcaster QoS (RELIABLE, KEEP_LAST 100): a KEEP_ALL writer would let 16 slow
  # tf2 listeners throttle the publisher far below 100k transforms/s.
  "$BIN/framegraph-load" --server spawn --domain "$DOM_CONSUMERS" --clients 0 --frames 1000 --publish-hz 100 \
    --publisher-history 100 --t0-ns "$T0" --warmup 0.5 --duration $((CD + 6)) --json >"$RAW/consumers_${model}_publisher.json" \
    2>"$RAW/consumers_${model}_publisher.err" &
  local PUB=$!
  sleep 4
  : >"$RAW/consumers_$model.json"
  for i in $(seq 1 16); do
    if [ "$model" = framegraph ]; then
      timeout -k 5 120 "$BIN/framegraph-load" --server connect --domain "$DOM_CONSUMERS" --clients 1 --client-mode threads \
        --no-publisher --frames 1000 --publish-hz 100 --t0-ns "$T0" --warmup 0 --mix lookup --rate 10 \
        --duration "$CD" --seed "$i" --json >>"$RAW/consumers_$model.json" 2>>"$RAW/consumers_$model.err" &
    else
      timeout -k 5 120 "$BIN/framegraph-tf2-listener" --domain "$DOM_CONSUMERS" --buffer "$model" --frames 1000 --lookup-hz 10 \
        --duration "$CD" >>"$RAW/consumers_$model.json" 2>>"$RAW/consumers_$model.err" &
    fi
    pids+=($!)
  done
  wait "${pids[@]}"
  wait $PUB
}
echo "consumers_tf2: framegraph-load --server spawn --domain $DOM_CONSUMERS --clients 0 --frames 1000 --publish-hz 100 --publisher-history 100 --t0-ns T0 --duration $((D * 2 + 6)) & 16 x framegraph-tf2-listener --domain $DOM_CONSUMERS --buffer tf2 --frames 1000 --lookup-hz 10 --duration $((D * 2))" >>"$LOG"
note consumers_tf2
consumers tf2
echo "consumers_framegraph: (same publisher) & 16 x framegraph-load --server connect --domain $DOM_CONSUMERS --clients 1 --client-mode threads --no-publisher --frames 1000 --publish-hz 100 --t0-ns T0 --mix lookup --rate 10 --duration $((D * 2))" >>"$LOG"
note consumers_framegraph
consumers framegraph

# ---- 5. ingest: 100,000 transforms/s (1000 frames at 100 Hz) while 16 clients query ----------
run ingest_16 "$BIN/framegraph-load" --server spawn --domain "$DOM_INGEST" --clients 16 --mix lookup --frames 1000 \
  --publish-hz 100 --publish-batch 100 --duration $((D * 2)) --timeout-ms 5000 --json

# ---- 6. scale: 10 vs 10,000 frames over DDS, in-process lookup cost vs frames, memory --------
run scale_dds_10 "$BIN/framegraph-load" --server spawn --domain "$DOM_SCALE" --clients 1 --mix lookup-interp --frames 10 \
  --publish-hz 2 --warmup 3 --duration "$D" --json
run scale_dds_10000 "$BIN/framegraph-load" --server spawn --domain "$DOM_SCALE" --clients 1 --mix lookup-interp \
  --frames 10000 --publish-hz 2 --publish-batch 500 --warmup 3 --duration "$D" --json
for impl in framegraph tf2; do
  for f in 10 100 1000 10000; do
    run "scale_lookup_${impl}_$f" "$BIN/framegraph-scale" lookup --impl "$impl" --frames "$f" --samples 100 --lookups 200000
  done
  run "memory_${impl}" "$BIN/framegraph-scale" memory --impl "$impl" --frames 1000 --history-s 10 --hz 100
done

note "measurements done in $(($(date +%s) - START)) s; writing $DOC"
echo "total_seconds: $(($(date +%s) - START))" >>"$LOG"
/usr/bin/python3 "$ROOT/tests/load/report.py" --raw "$RAW" --doc "$DOC" --duration "$D"
