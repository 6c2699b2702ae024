#!/usr/bin/env bash
# Check the ROS 2 test peers against each other, in a network namespace made
# for the run (root needed) and deleted afterwards, under three networks:
#   multicast  lo up, MULTICAST on, 224.0.0.0/4 routed to lo (what the tests use)
#   no-route   the same without the 224.0.0.0/4 route
#   no-mc      multicast to 224.0.0.0/4 dropped by nftables (skipped without nft):
#              discovery must come from the unicast peer 127.0.0.1
# plus a control under no-mc: the config without its peer list must NOT
# discover (shows no-mc really has no multicast).
#   tests/peers/ros2/selftest.sh [selftest.py args, e.g. --only motion]
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="$("$here/setup.sh")" || exit 1
ns="pctest-$$"
cleanup() { ip netns del "$ns" 2>/dev/null; rm -f "$tmpcfg"; }
tmpcfg="$(mktemp --suffix=.xml)"
trap cleanup EXIT
ip netns add "$ns" || exit 1
in_ns() { ip netns exec "$ns" "$@"; }
in_ns ip link set lo up
in_ns ip link set lo multicast on
in_ns ip route add 224.0.0.0/4 dev lo

failed=0
run() {
    echo "=== $1"
    shift
    if ! in_ns env "$@"; then failed=$((failed + 1)); fi
}
unset CYCLONEDDS_URI   # the peers' own loopback config
run "multicast" "$py" "$here/selftest.py" "$@"
in_ns ip route del 224.0.0.0/4 dev lo
run "no-route" "$py" "$here/selftest.py" "$@"
if command -v nft >/dev/null; then
    in_ns nft -f - <<'NFT'
table ip nomc {
  chain in  { type filter hook input  priority 0; ip daddr 224.0.0.0/4 drop; }
  chain out { type filter hook output priority 0; ip daddr 224.0.0.0/4 drop; }
}
NFT
    run "no-mc (unicast peer only)" "$py" "$here/selftest.py" "$@"
    sed '/<Peers>/,/<\/Peers>/d' "$here/cyclonedds-loopback.xml" > "$tmpcfg"
    echo "=== control: no-mc and no peer list, discovery must fail"
    out="$(in_ns env CYCLONEDDS_URI="file://$tmpcfg" "$py" "$here/selftest.py" --only motion 2>&1)"
    if echo "$out" | grep -q "^FAIL robot discovered"; then
        echo "ok   control: nothing discovered without the peer list"
    else
        echo "FAIL control: discovery worked without multicast or peers:"; echo "$out" | tail -3
        failed=$((failed + 1))
    fi
else
    echo "=== no-mc skipped: nft not installed (apt-get install nftables)"
fi
echo "selftest.sh: $failed network mode(s) failed"
[ "$failed" -eq 0 ]
