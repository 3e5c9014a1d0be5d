#!/usr/bin/env bash
# The status page in a real browser: framegraphd --http with the demo robot (`framegraph demo`),
# the page loaded in headless Chromium (Debian's chromium; exit 77 = skip when it is absent), and
# the DOM it rendered checked for the demo's frames: drawn (the SVG from Graphviz, its nodes
# painted with live rates and ages by the page's script) and listed (the table).
# FRAMEGRAPH_SCREENSHOT=FILE also writes a PNG of the page (docs/status_page.png comes from this).
source "$(dirname "$0")/../cli/lib.sh"

chromium=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $chromium ]]; then
  echo "SKIP: chromium is not installed (Debian package chromium; scripts/setup.sh installs it)"
  exit 77
fi
command -v dot >/dev/null || fail "Graphviz's dot is missing (scripts/setup.sh installs graphviz)"

port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
url="http://127.0.0.1:$port/"
start_server --http "127.0.0.1:$port"
background "$FG" demo --domain "$D" --duration 90

# The demo's frames are in (its statics arrive on TRANSIENT_LOCAL once matched).
frames_in() {
  /usr/bin/python3 - "$url" <<'PY'
import json, sys, urllib.request
status = json.load(urllib.request.urlopen(sys.argv[1] + "status.json", timeout=5))
names = {f["name"] for f in status["frames"]}
sys.exit(0 if {"map", "odom", "base_link", "laser", "camera"} <= names else 1)
PY
}
for _ in $(seq 100); do frames_in && break; sleep 0.1; done
frames_in || fail "the demo's frames never reached /status.json"
pass "the demo's frames are in /status.json"

# A fresh profile, nothing fetched but the page: no first-run, sync, component or background traffic.
browser() {
  timeout 90 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --disable-dev-shm-usage \
    --user-data-dir="$(mktemp -d "$WORK/chromium.XXXXXX")" --virtual-time-budget=4000 "$@" "$url"
}
browser --dump-dom >"$WORK/dom.html" 2>"$WORK/chromium.log" || {
  tail -20 "$WORK/chromium.log" >&2
  fail "chromium --dump-dom failed"
}
dom="$WORK/dom.html"
[[ -s $dom ]] || { tail -20 "$WORK/chromium.log" >&2; fail "chromium printed no DOM"; }

expect_in "$dom" '<div id="tree-svg"><svg'
for frame in map odom base_link laser camera; do
  expect_in "$dom" "<title>$frame</title>"          # a node of the drawing
  expect_in "$dom" "data-frame=\"$frame\""          # a row of the table
done
pass "drawing and table show map, odom, base_link, laser, camera"

# The script painted the live numbers into the drawing: base_link's node carries its rate and age
# (the layout's placeholder "000.0 Hz  00.00 s" is gone), its row says 50 Hz, the mounts are static.
/usr/bin/python3 - "$dom" <<'PY' || fail "the page's live values are not in the DOM"
import re, sys
dom = open(sys.argv[1], encoding="utf-8").read()
node = re.search(r"<title>base_link</title>(.*?)</g>", dom, re.S)
assert node, "no base_link node"
live = re.findall(r">(\d+\.\d) Hz  (\d+\.\d\d) s<", node.group(1))
assert live, "base_link's node has no live rate and age: " + node.group(1)[:400]
rate = float(live[0][0])
assert 45 <= rate <= 55, "base_link drawn at %s Hz, the demo publishes 50" % rate
assert "000.0 Hz" not in node.group(1), "placeholder left"
row = re.search(r'<tr class="[a-z]+" data-frame="base_link">(.*?)</tr>', dom, re.S)
assert row and re.search(r'<td class="num rate">(4[5-9]|5[0-5])\.\d</td>', row.group(1)), row and row.group(1)
for mount in ("laser", "camera", "odom"):
    r = re.search(r'<tr class="static" data-frame="%s">(.*?)</tr>' % mount, dom, re.S)
    assert r and '<td class="kind">static</td>' in r.group(1), mount + " is not marked static"
assert 'id="error"></div>' in dom, "the page reports an error"
print("base_link drawn at %s Hz, %s s old" % live[0])
PY
pass "live rate and age painted into the drawing; static frames marked"
expect_in "$dom" "domain $D"

if [[ -n ${FRAMEGRAPH_SCREENSHOT:-} ]]; then
  browser --screenshot="$FRAMEGRAPH_SCREENSHOT" --window-size=1100,620 --hide-scrollbars >"$WORK/shot.log" 2>&1 ||
    { tail -20 "$WORK/shot.log" >&2; fail "chromium --screenshot failed"; }
  [[ -s $FRAMEGRAPH_SCREENSHOT ]] || fail "no screenshot written"
  pass "screenshot in $FRAMEGRAPH_SCREENSHOT"
fi
stop_server
