#!/usr/bin/env bash
# Traffic is encrypted: a capture on lo (tcpdump) of this test's DDS ports, while a publisher sends
# a static transform with a unique frame name and a client looks it up (so the name travels in a
# transform, a request and a reply), holds that name nowhere in plain text with the deployment's
# PKI (ENCRYPT), and does hold it (the controls) with a PKI whose governance protects nothing
# (--protection NONE) and without security at all.
# Skipped (exit 77) if tcpdump is missing or cannot capture here (it needs root or CAP_NET_RAW).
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
  timeout 90 tcpdump -i lo -U -s 0 -w "$cap" "udp and portrange $port_lo-$port_hi" 2>"$WORK/tcpdump-$label.err" &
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
  sleep 0.5
  kill -INT "$tcpdump_pid"
  wait "$tcpdump_pid" 2>/dev/null || true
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
