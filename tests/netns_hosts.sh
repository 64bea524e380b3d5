# Three hosts out of Linux network namespaces, for the multi-host tests (sourced by
# netns_multihost.sh and netns_fleet100.sh): namespaces ${tag}h0..h2 joined by veth pairs
# through the bridge ${tag}br, host i at $net.(i + 1), multicast routed; a DDS domain from
# 201..232 that no other run of these tests holds ($domain); a work folder ($work); every
# process in pids() stopped, and the namespaces removed, on exit. Exits 77 (skipped) where
# namespaces cannot be made. Needs: tag, net.
domain=""
for d in $(seq 201 232); do
  exec {lockfd}> "/tmp/uavcov-domain-$d.lock" || continue
  if flock -n "$lockfd"; then domain=$d; break; fi
  exec {lockfd}>&-
done
[ -n "$domain" ] || { echo "FAIL: no free DDS domain"; exit 1; }
work=$(mktemp -d)
pids=()
cleanup() {
  # A pid here is the background shell of on(); its child (timeout, which ip netns exec
  # became) goes first, or it outlives the test (a discovery server did, for 10 minutes).
  for p in "${pids[@]}"; do pkill -P "$p" 2> /dev/null; kill "$p" 2> /dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do pkill -9 -P "$p" 2> /dev/null; kill -9 "$p" 2> /dev/null; done
  for i in 0 1 2; do ip netns del "${tag}h$i" 2> /dev/null; done
  ip link del "${tag}br" 2> /dev/null
  rm -rf "$work"
}
trap cleanup EXIT

if ! ip netns add "${tag}h0" 2> /dev/null; then echo "SKIP: cannot create network namespaces here"; exit 77; fi
ip link add "${tag}br" type bridge || exit 1
ip link set "${tag}br" up
for i in 0 1 2; do
  [ "$i" = 0 ] || ip netns add "${tag}h$i"
  ip link add "${tag}v$i" type veth peer name "${tag}p$i"
  ip link set "${tag}p$i" netns "${tag}h$i"
  ip link set "${tag}v$i" master "${tag}br" up
  ip netns exec "${tag}h$i" ip link set lo up
  ip netns exec "${tag}h$i" ip addr add "$net.$((i + 1))/24" dev "${tag}p$i"
  ip netns exec "${tag}h$i" ip link set "${tag}p$i" up
  ip netns exec "${tag}h$i" ip route add 224.0.0.0/4 dev "${tag}p$i"
done
