#!/usr/bin/env bash
# monitor: per-frame rate and delay from the transform topics (no server needed).
source "$(dirname "$0")/lib.sh"

background "$FG" publish --parent odom --child base_link --rate 50 --duration 30 --domain "$D"
background "$FG" publish --static --parent base_link --child laser --x 0.1 --duration 30 --domain "$D"
sleep 0.5
expect_exit 0 "$FG" monitor --duration 3 --once --domain "$D"
expect_in "$WORK/out" "RATE [Hz]"
line=$(grep -E "^base_link " "$WORK/out") || { cat "$WORK/out"; fail "no base_link line"; }
rate=$(echo "$line" | awk '{ print $4 }')
delay_avg=$(echo "$line" | awk '{ print $5 }')
[[ $(echo "$rate > 30 && $rate < 70" | bc) -eq 1 ]] || fail "base_link rate $rate, want about 50"
[[ $(echo "$delay_avg >= 0 && $delay_avg < 0.5" | bc) -eq 1 ]] || fail "base_link delay $delay_avg"
grep -qE "^laser +base_link +1 +static" "$WORK/out" || { cat "$WORK/out"; fail "laser static line"; }
expect_in "$WORK/out" "framegraph publish"
pass "rate $rate Hz, delay avg $delay_avg s, static laser seen with its authority"

# Refreshing output: one report per --interval, plus the final one.
expect_exit 0 "$FG" monitor --duration 1.2 --interval 0.5 --domain "$D"
reports=$(grep -c "^framegraph monitor:" "$WORK/out")
[[ $reports -ge 3 ]] || fail "monitor printed $reports reports in 1.2 s at 0.5 s intervals"
pass "refreshes every --interval ($reports reports)"

expect_exit 2 "$FG" monitor --once --domain "$D"
expect_exit 0 "$FG" monitor --help
pass "usage"
