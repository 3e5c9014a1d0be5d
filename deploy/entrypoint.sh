#!/bin/sh
# framegraph container entrypoint (runs under catatonit, which is PID 1, forwards SIGTERM/SIGINT and
# reaps). It turns the container's environment into framegraphd flags and then execs, so the
# server itself receives the signals and its exit code is the container's.
#
#   (no arguments) or first argument starting with "-":  framegraphd [env-derived flags] ARGS...
#   framegraphd ARGS... :                                  the same, explicitly
#   any other command (framegraph, framegraph-check, sh): exec'd as is
#
# Environment (a flag given as an argument wins over its variable):
#   FRAMEGRAPH_CONFIG       path of the JSON config file  (default /etc/framegraph/config.json if present)
#   FRAMEGRAPH_CONFIG_JSON  the JSON config itself; written to a private file and used instead
#   FRAMEGRAPH_DOMAIN       DDS domain id                 (--domain)
#   FRAMEGRAPH_LOG_LEVEL    trace|debug|info|warn|error|off (--log-level)
#   FRAMEGRAPH_HTTP         HTTP endpoint, PORT or IPV4:PORT (--http; e.g. 0.0.0.0:9464 for probes
#                           and scrapes from outside the pod)
#   CYCLONEDDS_URI          Cyclone configuration (read by Cyclone itself; replaces the embedded
#                           loopback default)
# Everything framegraphd logs (spdlog writes to stderr) goes to stdout, the container log.
set -eu

case "${1:-}" in
  "" | -*) ;;
  framegraphd) shift ;;
  *) exec "$@" ;;
esac

# True if the arguments already carry flag $1 (as "--flag value" or "--flag=value").
has_flag() {
  flag=$1
  shift
  for arg in "$@"; do
    case "$arg" in "$flag" | "$flag"=*) return 0 ;; esac
  done
  return 1
}

config=${FRAMEGRAPH_CONFIG:-}
if [ -n "${FRAMEGRAPH_CONFIG_JSON:-}" ]; then
  dir=$(mktemp -d)
  printf '%s\n' "$FRAMEGRAPH_CONFIG_JSON" > "$dir/config.json"
  config=$dir/config.json
elif [ -z "$config" ] && [ -f /etc/framegraph/config.json ]; then
  config=/etc/framegraph/config.json
fi
if [ -n "$config" ] && ! has_flag --config "$@"; then set -- --config "$config" "$@"; fi
if [ -n "${FRAMEGRAPH_DOMAIN:-}" ] && ! has_flag --domain "$@"; then set -- --domain "$FRAMEGRAPH_DOMAIN" "$@"; fi
if [ -n "${FRAMEGRAPH_LOG_LEVEL:-}" ] && ! has_flag --log-level "$@"; then
  set -- --log-level "$FRAMEGRAPH_LOG_LEVEL" "$@"
fi
if [ -n "${FRAMEGRAPH_HTTP:-}" ] && ! has_flag --http "$@"; then set -- --http "$FRAMEGRAPH_HTTP" "$@"; fi
exec /usr/local/bin/framegraphd "$@" 2>&1
