#!/usr/bin/env bash
# 100 UAV processes on three hosts: three Linux network namespaces joined by veth pairs
# through a bridge (as netns_multihost.sh). Host 0 runs a Fast DDS discovery server, the
# world and the coordinator; hosts 1 and 2 run 50 agent processes each; everything over UDP,
# discovered through the server only. One untrained episode of 100 UAVs on 300 m x 300 m
# must equal the in-process run bit for bit. Prints how long discovery took (from the
# coordinator's start to the run's start) and the resident memory of every process (VmRSS,
# sampled during the episode). Needs root; exits 77 (skipped) without it.
#   netns_fleet100.sh UAVCOV_BIN SOURCE_DIR [AGENTS]
set -u
bin=$1
src=$2
n=${3:-100}
if [ "$(id -u)" != 0 ]; then echo "SKIP: the multi-host test needs root (ip netns)"; exit 77; fi
if ! command -v ip > /dev/null; then echo "SKIP: no ip command (iproute2)"; exit 77; fi
server_bin=/usr/bin/fast-discovery-server
[ -x "$server_bin" ] || { echo "SKIP: no $server_bin (fastdds-tools)"; exit 77; }

tag="uf$(( $$ % 100000 ))"
net="10.$(( 100 + ($$ + 37) % 100 )).$(( ($$ + 11) % 250 ))"
. "$(dirname "$0")/netns_hosts.sh"

# 100 UAVs on 300 m x 300 m (a 48 x 48 map); deadlines sized for 102 processes on 2 cores.
common=(--set area.width=300 --set area.height=300 --set "agents.count=$n" --set network.transport=udp
        --set network.discovery_timeout=240 --set network.deadline=60)
on() { local host=$1; shift; ip netns exec "${tag}h$host" timeout 600 "$@"; }
# Secured, as roles started by hand are by default: one folder of `security init`, the
# discovery server authenticating with its own identity (discovery-server.xml).
"$bin" security init "$work/sec" --agents "$n" > /dev/null || { echo "FAIL: security init"; exit 1; }
rm -f "$work/sec/ca.key"
common+=(--set "security.dir=$work/sec")

"$bin" episode "${common[@]}" --log-level warn --json > "$work/local.json" || { echo "FAIL: the in-process episode"; exit 1; }

on 0 "$server_bin" -i 0 -l "$net.1" -p 11811 -x "$work/sec/discovery-server.xml" > "$work/server.log" 2>&1 & pids+=($!)
sleep 1
# A secured server's GUID prefix comes from its certificate: the clients are told it.
prefix=$(sed -n 's/.*Server GUID prefix: //p' "$work/server.log")
[ -n "$prefix" ] || { echo "FAIL: the discovery server did not start"; cat "$work/server.log"; exit 1; }
common+=(--set "network.discovery_server=$net.1:11811@$prefix")
t0=$(date +%s.%N)
on 0 "$bin" world "${common[@]}" --log-level warn --domain "$domain" 2> "$work/world.log" & pids+=($!)
# Agents in waves of $wave, one wave every $gap s: Fast DDS's discovery server stops matching
# when ~100 participants register at the same instant (eProsima/Fast-DDS#5767, #6383; seen
# here with 2.9.1: 35 of 100 agents never matched the coordinator).
wave=${WAVE:-10}
gap=${GAP:-2}
half=$(( n / 2 ))
for i in $(seq 0 $(( n - 1 ))); do
  host=$(( i < half ? 1 : 2 ))
  on "$host" "$bin" agent --id "$i" --algo miq "${common[@]}" --log-level warn --domain "$domain" 2> "$work/agent-$i.log" & pids+=($!)
  if [ $(( (i + 1) % wave )) = 0 ]; then sleep "$gap"; fi
done
on 0 "$bin" coordinator "${common[@]}" --domain "$domain" --json --log-level info > "$work/net.json" 2> "$work/coordinator.log" &
coord=$!
pids+=($coord)

# Discovery: until the coordinator starts the run. Memory: every uavcov process's VmRSS
# once the run is going (the largest of three samples a second apart).
started=""
for _ in $(seq 2400); do
  if grep -qs ' starts$' "$work/coordinator.log"; then started=$(date +%s.%N); break; fi
  kill -0 "$coord" 2> /dev/null || break
  sleep 0.1
done
# Memory: every uavcov process's resident set (ps, one call per sample), the largest of the
# samples taken every 0.5 s from the run's start to its end.
declare -A rss role
if [ -n "$started" ]; then
  while kill -0 "$coord" 2> /dev/null; do
    while read -r p kb r; do
      [ "${rss[$p]:-0}" -lt "$kb" ] && rss[$p]=$kb
      role[$p]=$r
    done < <(ps -eo pid=,rss=,args= | awk -v d="$domain" -v b="$bin" \
               '$3 == b && ($4 == "world" || $4 == "agent" || $4 == "coordinator") && $0 ~ ("--domain " d "( |$)") {print $1, $2, $4}')
    sleep 0.5
  done
fi
wait "$coord"
status=$?
t1=$(date +%s.%N)
fail=0
if [ "$status" != 0 ] || [ -z "$started" ]; then
  echo "FAIL: the $n-agent fleet did not finish (coordinator exit $status)"
  tail -n 5 "$work/coordinator.log" "$work/world.log"
  keep="/tmp/uavcov-fleet100-failed-$$"
  cp -r "$work" "$keep" && echo "logs kept in $keep"
  exit 1
fi
field() { /usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
for f in "j['trajectory_hash']" "j['T']" "j['ticks']" "j['decisions']"; do
  a=$(field "$work/local.json" "$f"); b=$(field "$work/net.json" "$f")
  if [ "$a" = "$b" ]; then echo "ok: $f = $a"; else echo "FAIL: $f: in-process $a, over DDS $b"; fail=1; fi
done
# The figures.
agents_kb=(); others=""
for p in "${!rss[@]}"; do
  case "${role[$p]:-}" in
    agent) agents_kb+=("${rss[$p]}") ;;
    world) others+=" world $(( rss[$p] / 1024 )) MiB" ;;
    coordinator) others+=" coordinator $(( rss[$p] / 1024 )) MiB" ;;
  esac
done
stats=$(printf '%s\n' "${agents_kb[@]}" | sort -n | awk '{a[NR]=$1; s+=$1} END {if (NR) printf "%d agents: min %.0f, median %.0f, max %.0f, total %.0f MiB", NR, a[1]/1024, a[int((NR+1)/2)]/1024, a[NR]/1024, s/1024}')
joined=$(sed -n 's/.*everyone joined in \([0-9.]*\) s.*/\1/p' "$work/coordinator.log" | head -1)
printf 'discovery: every process joined the coordinator %s s after its start (%.1f s after the first process started); episode and stop: %.1f s\n' \
  "$joined" "$(echo "$started - $t0" | bc)" "$(echo "$t1 - $started" | bc)"
echo "resident memory: $stats;$others"
[ "$fail" = 0 ] && echo "$n agent processes on three namespaced hosts: the episode is bit-identical to in-process"
exit "$fail"
