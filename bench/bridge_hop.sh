#!/usr/bin/env bash
# The one-way hop across two iceoryx2 domains joined by zenoh on localhost
# TCP (issue 18): horizon-bridge against iceoryx2's own link tunnel, ROUNDS
# rounds of SECONDS_EACH s each, the carriers interleaved (bridge, tunnel, bridge,
# ...), a 1 kHz JointState stream one way and a 100 Hz Horizon (157 kB) the
# other (bench/examples/bridge_hop.rs). Per-run JSON on stderr, the merged
# table on stdout (for bench/RESULTS.md §2c).
#
# The tunnel is not part of the workspace (its zenoh build with every
# transport costs about 9 min); install it once, out of tree:
#   nice -n 19 cargo install iceoryx2-integrations-zenoh-link-tunnel-cli \
#       --version 0.10.0 --root /tmp/iox2tunnel
# Without it only the bridge is measured (said loudly).
# Usage: [ROUNDS=3] [SECONDS_EACH=10] [CARRIERS=bridge,bridge@20,tunnel] [TUNNEL_BIN=...] bench/bridge_hop.sh
# (bridge@US: the bridge with --poll-us US)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${ROUNDS:-3}
seconds=${SECONDS_EACH:-10}
tunnel=${TUNNEL_BIN:-/tmp/iox2tunnel/bin/iox2-link-tunnel-zenoh}
nice -n 19 cargo build -q -p horizon-bridge-service
nice -n 19 cargo build -q -p horizon-bench --example bridge_hop
carriers=${CARRIERS:-bridge,tunnel}
if [ ! -x "$tunnel" ]; then
  echo "SKIP tunnel: $tunnel not installed (see the comment at the top of $0); measuring the bridge only" >&2
  carriers=bridge
fi
TUNNEL_BIN=$tunnel BRIDGE_BIN=target/debug/horizon-bridge \
  target/debug/examples/bridge_hop "$rounds" "$seconds" "$carriers"
