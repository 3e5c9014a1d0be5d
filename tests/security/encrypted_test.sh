#!/usr/bin/env bash
# Traffic is encrypted: a capture on lo (tcpdump) of this test's DDS ports, while a publisher sends
# a static transform with a unique frame name and a client looks it up (so the name travels in a
# transform, a request and a reply), holds that name nowhere in plain text with the deployment's
# PKI (ENCRYPT), and does hold it (the controls) with a PKI whose governance protects nothing
# (--protection NONE) and without security at all.
# Skipped (exit 77) if tcpdump is missing or cannot capture here (it needs root or CAP_NET_RAW).
#
# Every capture must hold the whole exchange, or a "never appears" proves nothing and a control
# fails for no reason. libpcap (TPACKET_V3) hands tcpdump packets a block at a time, a block
# being released when full or after tcpdump's 1 s timeout, and tcpdump stopped by a signal writes
# none of the block in progress: the capture lost its last second or so, which is where the frame
# name travels (the exchange takes about a second). So an end marker (one UDP datagram sent after
# the exchange) must be in the file before tcpdump is stopped: packets are written in order, so
# everything before it is too. And tcpdump must report no packet dropped by the kernel. (Not
# --immediate-mode: one wake-up per packet lost hundreds of packets of each discovery burst on
# the loaded 2-core machine, even with a 16 MiB buffer; the block-wise default lost none.)
source "$(dirname "$0")/lib.sh"

command -v tcpdump >/dev/null || { echo "SKIP: tcpdump is not installed (scripts/setup.sh installs it)"; exit 77; }
# Cyclone's ports for domain D: 7400 + 250 D + (0..249) (discovery and user data, every index).
port_lo=$((7400 + 250 * D))
port_hi=$((port_lo + 249))
probe=$WORK/probe.pcap
timeout 3 tcpdump -i lo -c 1 -w "$probe" "udp and portrange $port_lo-$port_hi" >/dev/null 2>"$WORK/tcpdump.err" || true
if grep -qiE "permission|operation not permitted|not supported|no such device" "$WORK/tcpdump.err"; then
  echo "SKIP: tcpdump cannot capture on lo here: $(head -1 "$WORK/tcpdump.err")"
  exit 77
fi

# capture NAME PKI: the traffic described above under capture into $WORK/NAME.pcap; PKI is a test
# PKI (main, plain) or "none".
capture() {
  local label=$1 pki=$2 frame
  frame=$(unique_frame "secretframe_$label")
  local cap=$WORK/$label.pcap
  timeout 90 tcpdump -i lo -B 16384 -U -s 0 -w "$cap" "udp and portrange $port_lo-$port_hi" \
    2>"$WORK/tcpdump-$label.err" &
  local tcpdump_pid=$!
  PIDS+=("$tcpdump_pid")

  for _ in $(seq 50); do grep -q "listening on" "$WORK/tcpdump-$label.err" && break; sleep 0.1; done
  grep -q "listening on" "$WORK/tcpdump-$label.err" || fail "tcpdump did not start: $(cat "$WORK/tcpdump-$label.err")"
  if [[ $pki == none ]]; then
    PROBE_IDENTITY=none start_server
  else
    PROBE_IDENTITY=$pki/admin start_secure_server "$pki/server"
  fi
  local publisher=$pki/publisher client=$pki/client
  [[ $pki != none ]] || { publisher=none; client=none; }
  bg_as "$publisher" "$FG" publish --static --parent world --child "$frame" --x 1 --domain "$D" --duration 30
  local publisher_pid=$LAST_PID
  local deadline=$((SECONDS + 20))
  until as "$client" "$FG" lookup world "$frame" --domain "$D" --timeout 2 >"$WORK/out" 2>"$WORK/err"; do
    ((SECONDS < deadline)) || { cat "$WORK/err" >&2; fail "$label: the lookup of $frame never succeeded"; }
    sleep 0.5
  done
  kill -TERM "$publisher_pid"
  wait "$publisher_pid" 2>/dev/null || true
  stop_server
  # The end marker: once it is in the file, so is everything captured before it.
  local marker="framegraph-capture-end-$label-$$-$RANDOM"
  local _
  for _ in $(seq 50); do  # libpcap releases a block within its 1 s timeout
    printf '%s' "$marker" >"/dev/udp/127.0.0.1/$port_lo" 2>/dev/null || true
    sleep 0.1
    grep -a -q -F "$marker" "$cap" && break
  done
  kill -INT "$tcpdump_pid"
  wait "$tcpdump_pid" 2>/dev/null || true
  local stats
  stats=$(grep -E "packets (captured|received by filter|dropped by kernel)" "$WORK/tcpdump-$label.err" | tr '\n' ' ')
  grep -a -q -F "$marker" "$cap" ||
    fail "$label: the capture is incomplete: the end marker sent after the exchange is not in it ($stats)"
  grep -q "^0 packets dropped by kernel" "$WORK/tcpdump-$label.err" ||
    fail "$label: the capture is incomplete: tcpdump lost packets ($stats)"
  packets=$(tcpdump -r "$cap" 2>/dev/null | wc -l)
  ((packets > 20)) || fail "$label: only $packets packets captured on ports $port_lo-$port_hi"
  hits=$( (grep -a -o -F "$frame" "$cap" || true) | wc -l)
  echo "  $label: $packets packets, frame name $frame in plain text $hits times"
}

capture encrypted main
[[ $hits -eq 0 ]] || fail "with encryption on, the frame name is in plain text $hits times in the capture"
pass "encrypted: the frame name never appears in the capture ($packets packets)"

capture unprotected plain
[[ $hits -gt 0 ]] || fail "with --protection NONE the frame name should be readable in the capture (the test's control)"
pass "control, security without encryption: the frame name is readable"

capture unsecured none
[[ $hits -gt 0 ]] || fail "without security the frame name should be readable in the capture (the test's control)"
pass "control, no security: the frame name is readable"
