#!/usr/bin/env bash
# Multi-host test: three Linux network namespaces joined by veth pairs through a bridge act
# as three hosts. The world and the coordinator run on host 0, agents 0 and 1 on host 1,
# agent 2 on host 2, over UDP only. The result must equal the in-process run bit for bit:
# an untrained episode (trajectory hash) and a short MI-Q training (history, test episode,
# Q-tables), an MC-Q training (neighbours' ξ queries cross hosts), a faulted episode (link
# losses, a delay, a partition, a lost UAV), and an episode discovered through unicast
# initial peers and through a Fast DDS discovery server; and the MI-Q training with agent 2
# the Python agent of tools/python/examples/bus_agent.py. Needs root; exits 77
# (skipped) without it.
#   netns_multihost.sh UAVCOV_BIN SOURCE_DIR
set -u
bin=$1
src=$2
if [ "$(id -u)" != 0 ]; then echo "SKIP: the multi-host test needs root (ip netns)"; exit 77; fi
if ! command -v ip > /dev/null; then echo "SKIP: no ip command (iproute2)"; exit 77; fi

tag="uc$(( $$ % 100000 ))"
net="10.$(( 100 + $$ % 100 )).$(( $$ % 250 ))"
. "$(dirname "$0")/netns_hosts.sh"

scenario="$src/scenarios/paper/fixed-start.yaml"
# Secured, as roles started by hand are by default: one folder of `security init` for the
# fleet (on real hosts, copied to each without ca.key: docs/security.md).
"$bin" security init "$work/sec" --agents 3 > /dev/null || { echo "FAIL: security init"; exit 1; }
rm -f "$work/sec/ca.key"
sec=(--set "security.dir=$work/sec")
common=(--scenario "$scenario" --set network.transport=udp --set network.deadline=20 --log-level warn "${sec[@]}")
on() { local host=$1; shift; ip netns exec "${tag}h$host" timeout 120 "$@"; }

agent2=("$bin")  # how agent 2 (host 2) is started: the C++ role, or (step 2b) the Python agent
run_fleet() {  # $1: domain, rest: coordinator arguments (--algo first if any)
  local d=$1; shift
  local algo=(--algo miq)
  if [ "${1:-}" = --algo ]; then algo=(--algo "$2"); fi
  on 0 "$bin" world "${common[@]}" --domain "$d" & pids+=($!)
  on 1 "$bin" agent --id 0 "${algo[@]}" "${common[@]}" --domain "$d" & pids+=($!)
  on 1 "$bin" agent --id 1 "${algo[@]}" "${common[@]}" --domain "$d" & pids+=($!)
  on 2 "${agent2[@]}" agent --id 2 "${algo[@]}" "${common[@]}" --domain "$d" & pids+=($!)
  on 0 "$bin" coordinator "${common[@]}" --domain "$d" --json "$@"
}

fail=0
check() {  # $1 what, $2 expected, $3 got
  if [ "$2" = "$3" ]; then echo "ok: $1"; else echo "FAIL: $1: expected $2, got $3"; fail=1; fi
}
field() { /usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# 1. An untrained episode.
"$bin" episode "${common[@]}" --json > "$work/local-episode.json" || exit 1
run_fleet "$domain" > "$work/net-episode.json" || { echo "FAIL: the multi-host episode did not finish"; exit 1; }
wait
check "episode trajectory hash" "$(field "$work/local-episode.json" "j['trajectory_hash']")" \
      "$(field "$work/net-episode.json" "j['trajectory_hash']")"
check "episode T" "$(field "$work/local-episode.json" "j['T']")" "$(field "$work/net-episode.json" "j['T']")"

# 2. A short MI-Q training.
"$bin" train --algo miq --episodes 25 "${common[@]}" --json > "$work/local-train.json" || exit 1
run_fleet "$domain" --train --train-episodes 25 > "$work/net-train.json" || { echo "FAIL: the multi-host training did not finish"; exit 1; }
wait
for f in "j['history']" "j['T_final']" "j['final']['trajectory_hash']" "j['q_checksums']" "j['T_untrained']"; do
  check "training $f" "$(field "$work/local-train.json" "$f")" "$(field "$work/net-train.json" "$f")"
done
# 2b. The same with agent 2 an agent whose fleet protocol is written in Python
#     (tools/python/examples/bus_agent.py, docs/python.md) on its host of its own.
agent2=(/usr/bin/python3 "$src/tools/python/examples/bus_agent.py" "$bin")
run_fleet "$domain" --train --train-episodes 25 > "$work/net-train-py.json" || { echo "FAIL: the multi-host training with a Python agent did not finish"; exit 1; }
wait
agent2=("$bin")
for f in "j['history']" "j['final']['trajectory_hash']" "j['q_checksums']"; do
  check "training with a Python agent on host 2: $f" "$(field "$work/local-train.json" "$f")" "$(field "$work/net-train-py.json" "$f")"
done
# 3. A short MC-Q training: neighbours' ξ queries cross the namespaces too.
"$bin" train --algo mcq --episodes 30 "${common[@]}" --json > "$work/local-mcq.json" || exit 1
run_fleet "$domain" --algo mcq --train --train-episodes 30 > "$work/net-mcq.json" || { echo "FAIL: the multi-host MC-Q training did not finish"; exit 1; }
wait
for f in "j['history']" "j['final']['trajectory_hash']" "j['q_checksums']"; do
  check "MC-Q training $f" "$(field "$work/local-mcq.json" "$f")" "$(field "$work/net-mcq.json" "$f")"
done
# 4. A faulted run: link losses, a delay, a partition and agent 1 (on host 1) lost 40 s in:
#    the world's link filter and the lost UAV give the same bits on three hosts.
faults=(--set "faults.links=[{loss: 0.3}, {from: 0, to: 2, delay: 2, start: 10, end: 60}]"
        --set "faults.partitions=[{groups: [[0], [1, 2]], start: 20, end: 80}]"
        --set "faults.processes=[{agent: 1, kill: {episode: 0, time: 40}}]")
saved=("${common[@]}")
common+=("${faults[@]}")
"$bin" episode "${common[@]}" --json > "$work/local-faulted.json" || exit 1
# The faulted episode recorded from a host of its own: a recorder (the folder's 'observer')
# that every process waits for (network.observers), then checked against the in-process engine.
common+=(--set network.observers=1)
on 2 "$bin" record "${common[@]}" --domain "$domain" --out "$work/faulted.mcap" --algo miq --json > "$work/record.json" 2> "$work/record.err" & pids+=($!)
run_fleet "$domain" > "$work/net-faulted.json" || { echo "FAIL: the faulted multi-host episode did not finish"; exit 1; }
wait
for f in "j['trajectory_hash']" "j['T']" "j['lost_agents']" "j['lost_exchanges']" "j['delayed_positions']"; do
  check "faulted episode $f" "$(field "$work/local-faulted.json" "$f")" "$(field "$work/net-faulted.json" "$f")"
done
check "the faulted episode's recording from a third host" "True" "$(tail -1 "$work/record.json" | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['ok'])" 2>&1)"
replayed=$("$bin" replay "$work/faulted.mcap" --check 2>&1)
check "its replay --check" "identical" "${replayed%%:*}"
common=("${saved[@]}")
# 5. Without multicast discovery: unicast initial peers, then a Fast DDS discovery server.
for how in peers server; do
  if [ "$how" = peers ]; then
    common=(--scenario "$scenario" --set network.transport=udp --set "network.peers=$net.1,$net.2,$net.3" "${sec[@]}")
  else
    # The fleet's discovery server authenticates too (its identity and profile: security init).
    [ -x /usr/bin/fast-discovery-server ] || { echo "SKIP part: no fast-discovery-server"; continue; }
    on 0 /usr/bin/fast-discovery-server -i 0 -l "$net.1" -p 11811 -x "$work/sec/discovery-server.xml" > "$work/server.log" 2>&1 & pids+=($!)
    sleep 1
    # A secured server's GUID prefix comes from its certificate: the clients are told it.
    prefix=$(sed -n 's/.*Server GUID prefix: //p' "$work/server.log")
    common=(--scenario "$scenario" --set network.transport=udp --set "network.discovery_server=$net.1:11811@$prefix" "${sec[@]}")
  fi
  run_fleet "$domain" > "$work/net-$how.json" || { echo "FAIL: the episode with $how discovery did not finish"; fail=1; continue; }
  check "episode with $how discovery" "$(field "$work/local-episode.json" "j['trajectory_hash']")" \
        "$(field "$work/net-$how.json" "j['trajectory_hash']")"
done
for f in "$work"/net-*.json; do
  check "$(basename "$f") made secured" "authenticated" "$(field "$f" "j['made']['security']")"
done
[ "$fail" = 0 ] && echo "multi-host: 3 namespaces over UDP, secured, results identical to in-process"
exit "$fail"
