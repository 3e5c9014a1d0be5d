#!/bin/sh
# framegraph-check: the compose stack's checker (installed in the image as framegraph-check).
# Waits for framegraphd with a retry loop (Podman 4.3 has no healthchecks without systemd), then
# looks transforms up through the service and exits 0 only if every answer is right:
#   map -> dock          the static transform from the server's config file (deploy/config/framegraph.json)
#   base_link -> laser   the demo's static laser mount
#   base_link -> camera  the demo's static camera mount (pitched down 10°)
#   map -> odom          the demo's static map->odom
#   odom -> laser        through the demo's moving base: laser at height 0.15 m and at
#                        sqrt(radius² + 0.2²) from the circle's centre, wherever the robot is
#   odom -> base_link    twice, 0.5 s apart: the stamp advances and the robot has moved
#   map -> laser         the whole chain resolves
# Usage: framegraph-check [--domain N] [--timeout S] [--radius M]   (env: FRAMEGRAPH_DOMAIN,
# CHECK_TIMEOUT_S, DEMO_RADIUS_M). Exit 0: all right; 1: a wrong answer or the deadline passed.
set -eu

domain=${FRAMEGRAPH_DOMAIN:-0}
timeout_s=${CHECK_TIMEOUT_S:-60}
radius_m=${DEMO_RADIUS_M:-2.0}
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --radius) radius_m=$2; shift 2 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "framegraph-check: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

say() { echo "framegraph-check: $*"; }
fail() { say "FAIL: $*"; exit 1; }
start=$(date +%s)
deadline=$((start + timeout_s))
elapsed() { echo $(($(date +%s) - start)); }

# 1. The server answers (framegraph health exits 0 only when a request is answered in time).
attempt=0
until framegraph health --domain "$domain" --timeout 2 >/dev/null 2>&1; do
  attempt=$((attempt + 1))
  [ "$(date +%s)" -lt "$deadline" ] || fail "no framegraphd answered on domain $domain within ${timeout_s} s"
  sleep 1
done
say "framegraphd answers on domain $domain (after $attempt retries, $(elapsed) s)"

lookups='{"op":"lookup","target":"map","source":"dock","id":"dock"}
{"op":"lookup","target":"base_link","source":"laser","id":"laser"}
{"op":"lookup","target":"base_link","source":"camera","id":"camera"}
{"op":"lookup","target":"map","source":"odom","id":"odom"}
{"op":"lookup","target":"odom","source":"laser","id":"laser_in_odom"}
{"op":"lookup","target":"map","source":"laser","id":"laser_in_map"}
{"op":"lookup","target":"odom","source":"base_link","id":"base"}'

# 2. Every frame is there (the demo may start after the checker): retry until all lookups succeed.
while :; do
  replies=$(printf '%s\n' "$lookups" | framegraph batch --domain "$domain" --timeout 2 2>&1) || true
  failed=$(printf '%s\n' "$replies" | grep -vc '"ok":true' || true)
  [ "$failed" -eq 0 ] && [ -n "$replies" ] && break
  [ "$(date +%s)" -lt "$deadline" ] || {
    printf '%s\n' "$replies"
    fail "lookups still failing after ${timeout_s} s"
  }
  sleep 1
done
say "all frames present ($(elapsed) s)"

reply() { printf '%s\n' "$replies" | grep "\"id\":\"$1\""; }
# field REPLY OBJECT KEY: the number at "OBJECT":{... "KEY":N ...}
field() {
  printf '%s' "$1" | sed -n "s/.*\"$2\":{[^}]*\"$3\":\([-+0-9.eE]*\).*/\1/p"
}
near() { awk -v a="$1" -v b="$2" -v t="${3:-1e-6}" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'; }
# expect_pose ID X Y Z QW QX QY QZ: the reply's translation and rotation (up to the sign of q).
expect_pose() {
  r=$(reply "$1")
  tx=$(field "$r" translation x); ty=$(field "$r" translation y); tz=$(field "$r" translation z)
  qw=$(field "$r" rotation w); qx=$(field "$r" rotation x); qy=$(field "$r" rotation y); qz=$(field "$r" rotation z)
  if awk -v w="$qw" 'BEGIN { exit !(w < 0) }'; then
    qw=$(awk -v v="$qw" 'BEGIN { print -v }'); qx=$(awk -v v="$qx" 'BEGIN { print -v }')
    qy=$(awk -v v="$qy" 'BEGIN { print -v }'); qz=$(awk -v v="$qz" 'BEGIN { print -v }')
  fi
  near "$tx" "$2" && near "$ty" "$3" && near "$tz" "$4" && near "$qw" "$5" && near "$qx" "$6" &&
    near "$qy" "$7" && near "$qz" "$8" || fail "$1: got $r, want translation ($2, $3, $4) rotation ($5, $6, $7, $8)"
  say "ok  $1: translation ($tx, $ty, $tz) rotation ($qw, $qx, $qy, $qz)"
}

# 3. The values.
expect_pose dock 3.0 -1.5 0.0 0.7071067811865476 0 0 0.7071067811865476
expect_pose laser 0.20 0 0.15 1 0 0 0
expect_pose camera 0.25 0 0.30 0.9961946980917455 0 0.0871557427476582 0
expect_pose odom 0.5 -0.25 0 0.9996875162757026 0 0 0.02499739591471233

r=$(reply laser_in_odom)
x=$(field "$r" translation x); y=$(field "$r" translation y); z=$(field "$r" translation z)
want=$(awk -v r="$radius_m" 'BEGIN { printf "%.9f", sqrt(r * r + 0.04) }')
got=$(awk -v x="$x" -v y="$y" 'BEGIN { printf "%.9f", sqrt(x * x + y * y) }')
near "$z" 0.15 && near "$got" "$want" 1e-4 || fail "laser_in_odom: got $r, want z 0.15 and distance $want from odom"
say "ok  laser_in_odom: height $z, distance $got from the circle's centre (want $want)"

r=$(reply laser_in_map)
z=$(field "$r" translation z)
near "$z" 0.15 || fail "laser_in_map: got $r, want z 0.15"
say "ok  laser_in_map: the chain map->odom->base_link->laser resolves (z $z)"

# 4. The robot moves: a second odom->base_link lookup 0.5 s later has a later stamp and another position.
stamp() { printf '%s' "$1" | sed -n 's/.*"stamp":\([-+0-9.eE]*\).*/\1/p'; }
first=$(reply base)
sleep 0.5
second=$(printf '%s\n' '{"op":"lookup","target":"odom","source":"base_link","id":"base"}' |
  framegraph batch --domain "$domain" --timeout 2) || fail "second odom->base_link lookup: $second"
s1=$(stamp "$first"); s2=$(stamp "$second")
x1=$(field "$first" translation x); y1=$(field "$first" translation y)
x2=$(field "$second" translation x); y2=$(field "$second" translation y)
moved=$(awk -v a="$x1" -v b="$y1" -v c="$x2" -v d="$y2" 'BEGIN { printf "%.4f", sqrt((a - c) ^ 2 + (b - d) ^ 2) }')
awk -v s1="$s1" -v s2="$s2" -v m="$moved" 'BEGIN { exit !(s2 > s1 && m > 0.01) }' ||
  fail "the demo robot does not move: stamps $s1 -> $s2, moved $moved m"
say "ok  base_link moves: stamp $s1 -> $s2, $moved m"
say "PASS ($(elapsed) s)"
