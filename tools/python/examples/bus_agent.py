#!/usr/bin/env python3
"""An agent process whose fleet protocol is written in Python (docs/python.md, "An agent over
the bus"): it flies in a launched fleet beside the C++ agents,

    build/uavcov launch --scenario scenarios/paper/rc50.yaml --episodes 4 \\
        --wrap 'agent-1=/usr/bin/python3 tools/python/examples/bus_agent.py'

and does, in this file, what docs/architecture.md ("An agent in any language") asks of any
agent process: join, contract, ready, requests, answers, rewards, checkpoints, the end, and
the admission of every sample. The samples are bytes on the wire, decoded and encoded here
from idl/uavcov.idl by uavcov.cdr (plain Python). From the project it takes only:

- uavcov.dds.Participant: a DDS participant as `agent-<i>` (DDS Security's identity when on),
  with the topic table's QoS, whose writers and readers carry raw CDR;
- uavcov.AgentBrain: the agent's core (γ-map, fusion, the cases of a decision, the learners),
  with the NumPy policy of agent.py choosing the case-1 decisions of its untrained
  episodes;
- uavcov.Scenario and uavcov.dds.contract: the scenario as the CLI loads it, and the contract
  values it announces.

So the fleet's result is the built-in agent's, bit for bit (tests/python/test_outside_agent.py),
for untrained runs and for `launch --train`, with MI-Q and with MC-Q, whose cooperative update
(5.2) asks the neighbours over the ξ topics: this file writes the queries, waits for the
answers and answers its neighbours' queries meanwhile.

Exit statuses are the roles': 0 run over, 1 a failure, 2 bad input (a refused contract, an
intrusion without DDS Security), 3 a silent peer; each is written to --exit-record as the
C++ roles write it, so the launcher names what happened.
"""
import argparse
import json
import logging
import os
import signal
import socket
import sys
import time

# The module beside the uavcov binary that launch names first: build/uavcov -> build/python.
if len(sys.argv) > 1:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[1])), "python"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import uavcov  # noqa: E402
from uavcov import cdr  # noqa: E402
from agent import policy as numpy_policy  # noqa: E402  (the thesis' untrained MI-Q rule in NumPy)

M = "uavcov::msg::"
WORLD, COORDINATOR = uavcov.dds.SENDER_WORLD, uavcov.dds.SENDER_COORDINATOR
MODES = {0: "untrained", 1: "learning", 2: "greedy", 3: "greedy_best"}
KILLED = 2            # RequestReason REASON_KILLED
CONTROL_START, CONTROL_CHECKPOINT, CONTROL_RUN_OVER, CONTROL_REFUSED = range(4)
STATUS_LEARNED, STATUS_SAVED = range(2)
MAX_WAITING = 64      # requests kept before their episode's start
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_SILENT = 0, 1, 2, 3
log = logging.getLogger("agent")


class Exit(Exception):
    """Ends the process: the status, the exit record's cause, and (a silent peer) who."""

    def __init__(self, status, cause, message, silent=""):
        super().__init__(message)
        self.status, self.cause, self.silent = status, cause, silent


def show(p):
    """A GUID prefix as the C++ roles print it (0f1e2d3c.4b5a6978.8796a5b4)."""
    h = p.hex()
    return f"{h[0:8]}.{h[8:16]}.{h[16:24]}"


def command_line(argv):
    """The agent role's command line as launch starts it (argv[0] the uavcov binary)."""
    a = argparse.ArgumentParser(prog="bus_agent.py", description=__doc__.split("\n\n")[0])
    a.add_argument("program")
    a.add_argument("role", choices=["agent"])
    a.add_argument("--id", type=int, required=True)
    a.add_argument("--algo", default="miq")
    a.add_argument("--save")
    a.add_argument("--load")
    a.add_argument("--scenario")
    a.add_argument("--set", action="append", default=[])
    a.add_argument("--seed")
    a.add_argument("--domain", type=int, default=0)
    a.add_argument("--log-level", default="info")
    a.add_argument("--log-file")
    a.add_argument("--exit-record")
    a.add_argument("--insecure", action="store_true")
    a.add_argument("--start-attempt", type=int, default=0)
    return a.parse_args(argv)


class Agent:
    def __init__(self, args, scenario):
        self.args, self.s = args, scenario
        self.id = args.id
        self.n = int(scenario.values()["agents.count"])
        values = scenario.values()
        self.deadline = float(values["network.deadline"])
        self.discovery_timeout = float(values["network.discovery_timeout"])
        self.r_ref = float(values["reward.r_ref"])
        self.secured = values["security.enabled"] in ("true", True)
        self.observers = int(values["network.observers"])
        self.types = cdr.Types.from_file()
        self.mcq = args.algo == "mcq"
        self.brain = uavcov.AgentBrain(scenario, self.id, args.algo,
                                       policy=numpy_policy if args.algo == "miq" else None, load=args.load,
                                       peers=self.ask if self.mcq else None)
        contract = uavcov.dds.contract(scenario, f"agent {self.id}", args.algo)
        self.join_fields = {
            "header": self.stamp(0, 0, -1), "protocol": contract["protocol"], "build": contract["build"][:96],
            "pid": os.getpid(), "host": socket.gethostname()[:63], "algo": contract["algo"], "ready": False,
            "scenario_hash": contract["scenario_hash"], "keys": [k[:320] for k in contract["keys"]],
        }
        # 1. Join: the participant as agent-<i>, the writers and readers the table gives an agent.
        self.bus = uavcov.dds.Participant(args.domain, scenario, uavcov.dds.agent_identity(self.id),
                                          uavcov.dds.participant_id_of(self.id))
        self.me = self.bus.prefix
        self.join = self.bus.writer(f"uavcov_join_{self.id}")
        self.decisions = self.bus.writer(f"uavcov_gamma_decision_{self.id}")
        self.status = self.bus.writer(f"uavcov_agent_status_{self.id}")
        self.control = self.bus.reader("uavcov_episode_control")
        self.requests = self.bus.reader(f"uavcov_decision_request_{self.id}")
        self.rewards = self.bus.reader("uavcov_episodic_reward")
        self.heartbeats = self.bus.reader("uavcov_heartbeat")
        for w, peer in ((self.join, "coordinator"), (self.decisions, "world"), (self.status, "coordinator")):
            self.bus.need(w, 1, peer)
        for r, peer in ((self.control, "coordinator"), (self.requests, "world"), (self.rewards, "coordinator")):
            self.bus.need(r, 1, peer)
        if self.observers > 0:
            self.bus.need(self.status, 1 + self.observers, "observer")
        if self.mcq:  # MC-Q's (5.2): a query topic per asked agent, an answer topic per asker
            others = self.others = tuple(j for j in range(self.n) if j != self.id)
            self.xi_query = {j: self.bus.writer(f"uavcov_xi_query_{j}") for j in others}
            self.xi_answer = {j: self.bus.writer(f"uavcov_xi_answer_{j}") for j in others}
            self.xi_queries = self.bus.reader(f"uavcov_xi_query_{self.id}")
            self.xi_answers = self.bus.reader(f"uavcov_xi_answer_{self.id}")
            for j in others:
                self.bus.need(self.xi_query[j], 1, uavcov.dds.agent_identity(j))
                self.bus.need(self.xi_answer[j], 1, uavcov.dds.agent_identity(j))
            self.bus.need(self.xi_answers, len(others))
            self.queries = 0
            self.gone_warned = set()
        # The run: who is who (world, coordinator, agents 0..N-1: 12-byte prefixes), once bound.
        self.run = 0
        self.members = [bytes(12)] * (self.n + 2)
        self.known = set()
        self.next_episode = 0
        self.flown = self.over = self.under_way = False
        self.episode, self.in_episode = 0, False
        self.stall = None
        self.pending = []
        self.rejected = {}
        self.announced = 0.0
        self.heard = {}      # sender -> monotonic time of its last heartbeat
        self.looped = None
        self.place = (0, -1)

    def stamp(self, run, episode, tick):
        return {"run": run, "episode": episode, "tick": tick, "sender": self.id}

    # --- 7. Admission: a sender the topic admits, the participant bound to it, this run ---
    def refuse(self, reader, participant, sender, why):
        key = f"{reader.kind} from sender {sender} (participant {show(participant)})"
        if key not in self.rejected:
            log.warning("refused: %s: %s (more of these are counted, not logged)", key, why)
        self.rejected[key] = self.rejected.get(key, 0) + 1
        if not self.secured and participant not in self.known:
            raise Exit(EXIT_BAD_INPUT, "bad-input",
                       f"participant {show(participant)}, not a member of this run, sent a sample ({reader.kind}) on "
                       f"{reader.topic} (refused: {why}); without DDS Security anyone on the domain can write to the "
                       "fleet, and a run written to cannot vouch for its result")

    def admitted(self, reader, type_name, senders):
        """The samples of `reader` now available that pass steps 1-3: (message, participant, bound)."""
        out = []
        for data, participant, _received, _sourced in reader.take():
            try:
                m = self.types.decode(M + type_name, data)
            except cdr.CdrError as e:
                self.refuse(reader, participant, "?", str(e))
                continue
            sender = m["header"]["sender"]
            if sender not in senders:
                self.refuse(reader, participant, sender, f"claims a sender that may not write {reader.topic}")
                continue
            if sender >= self.n:
                self.refuse(reader, participant, sender, f"agent {sender} does not exist")
                continue
            slot = 0 if sender == WORLD else 1 if sender == COORDINATOR else 2 + sender
            bound = self.members[slot] != bytes(12)
            if bound and self.members[slot] != participant:
                who = "the world" if sender == WORLD else "the coordinator" if sender == COORDINATOR else f"agent {sender}"
                self.refuse(reader, participant, sender, f"not the participant of {who} in this run")
                continue
            if self.run != 0 and m["header"]["run"] != self.run:
                if not self.secured and participant not in self.known:
                    self.refuse(reader, participant, sender, "of another run")
                continue  # another run's leftovers: dropped
            out.append((m, participant, bound))
        return out

    def members_of(self, members_bytes):
        if len(members_bytes) != 12 * (self.n + 2):
            raise ValueError(f"a members table of {len(members_bytes)} bytes, not 12 x {self.n + 2}")
        return [bytes(members_bytes[12 * k:12 * k + 12]) for k in range(self.n + 2)]

    # --- 2. Contract: a Join every 200 ms until this process flies ---
    def announce(self, ready):
        now = time.monotonic()
        if self.flown or self.over or self.join.matched < 1 or now - self.announced < 0.2:
            return
        self.join_fields["ready"] = ready
        self.join.write(self.types.encode(M + "Join", self.join_fields))
        self.announced = now

    # --- 3. Episodes, 6. checkpoints and the end: the coordinator's controls ---
    def poll_control(self):
        events = []
        for c, participant, _bound in self.admitted(self.control, "EpisodeControl", (COORDINATOR,)):
            h = c["header"]
            if self.run == 0:
                if c["command"] == CONTROL_REFUSED:
                    p = c["participants"]
                    if any(p[k:k + 12] == self.me for k in range(0, len(p) - 11, 12)):
                        raise Exit(EXIT_BAD_INPUT, "bad-input",
                                   f"the coordinator (participant {show(participant)}) refused the fleet: {c['reason']}")
                    continue
                if c["command"] != CONTROL_START or h["run"] == 0:
                    continue
                try:
                    table = self.members_of(c["members"])
                except ValueError as e:
                    self.refuse(self.control, participant, COORDINATOR, str(e))
                    continue
                if table[2 + self.id] != self.me or table[1] != participant:
                    if table[2 + self.id] != bytes(12) and self.id in c["alive"] and table[1] == participant:
                        raise Exit(EXIT_BAD_INPUT, "bad-input",
                                   f"two processes claim agent {self.id}: run {h['run']} flies participant "
                                   f"{show(table[2 + self.id])}, not this one ({show(self.me)})")
                    self.under_way = True
                    continue
                self.next_episode = h["episode"]
                self.members = table
                self.known.update(p for p in table if p != bytes(12))
                self.run = h["run"]
            if self.over:
                continue
            if c["command"] == CONTROL_RUN_OVER:
                self.over = True
                continue
            if c["command"] == CONTROL_CHECKPOINT:
                events.append(("checkpoint", c["learned"]))
                continue
            if c["command"] != CONTROL_START:
                self.refuse(self.control, participant, COORDINATOR, f"command {c['command']}")
                continue
            if h["episode"] < self.next_episode:
                continue  # a repeat
            try:
                start = self.start_of(c)
                table = self.members_of(c["members"])
                if table[2 + self.id] != self.me or table[1] != participant:
                    raise ValueError("members table that does not bind this process or its coordinator")
            except ValueError as e:
                self.refuse(self.control, participant, COORDINATOR, str(e))
                continue
            self.members = table
            self.known.update(p for p in table if p != bytes(12))
            self.next_episode = h["episode"] + 1
            events.append(("start", start))
        for kind, e in events:
            if kind == "checkpoint":
                self.checkpoint(e)
                continue
            self.start(e)
            if self.id in e["alive"]:
                self.flown = True

    def start_of(self, c):
        if len(c["starts"]) != 2 * self.n:
            raise ValueError(f"{len(c['starts'])} start values for {self.n} agents")
        if any(a < 0 or a >= self.n for a in c["alive"]):
            raise ValueError("an alive agent that does not exist")
        if any(v != v or v in (float("inf"), float("-inf")) for v in c["starts"]):
            raise ValueError("a start that is not finite")
        return {"episode": c["header"]["episode"], "mode": MODES[c["mode"]], "starts": c["starts"],
                "alive": sorted(set(c["alive"])), "process_faults": c["process_faults"], "learned": c["learned"]}

    def start(self, e):
        if self.id not in e["alive"]:  # lost earlier in the run: this episode goes on without us
            self.in_episode = False
            return
        if not self.flown:
            log.info("run %016x: taking part from episode %d", self.run, e["episode"])
            self.brain.learned = e["learned"]
        self.stall = self.brain.stall(e["episode"]) if e["process_faults"] else None
        if e["mode"] != "untrained" and not self.brain.learns:
            raise Exit(EXIT_FAILED, "failed",
                       f"the coordinator started a learning or greedy episode, but --algo {self.args.algo} does not learn")
        self.brain.start(e["episode"], e["mode"], e["starts"], e["alive"])
        self.episode, self.in_episode = e["episode"], True

    def checkpoint(self, want):
        if not self.args.save:
            raise Exit(EXIT_FAILED, "failed", "the coordinator asked for a checkpoint, but this agent has no --save folder")
        file = self.brain.save(self.args.save, want)
        log.info("saved %s", file)
        self.send_status({"header": {**self.stamp(self.run, self.next_episode, -1)}, "kind": STATUS_SAVED,
                          "learned": want, "q_entries": 0, "q_checksum": 0, "rejected": ""})

    def send_status(self, st):
        self.status.write(self.types.encode(M + "AgentStatus", st))

    # --- 4. Requests and answers ---
    def take_requests(self):
        for m, participant, bound in self.admitted(self.requests, "DecisionRequest", (WORLD,)):
            if not self.pending and self.handle(m, participant, bound):
                continue
            if len(self.pending) >= MAX_WAITING:
                self.refuse(self.requests, participant, WORLD, f"more than {MAX_WAITING} waiting for their episode")
                continue
            self.pending.append((m, participant, bound))

    def answer(self):
        left = []
        for p in self.pending:
            if not self.handle(*p):
                left.append(p)
        self.pending = left

    def handle(self, m, participant, bound):
        """True when the request is answered or dropped, False when it waits for its episode."""
        h = m["header"]
        if self.run == 0 or h["episode"] >= self.next_episode:
            return False
        if not bound and participant != self.members[0]:
            self.refuse(self.requests, participant, WORLD, "not the participant of the world in this run")
            return True
        if h["run"] != self.run or h["episode"] != self.episode or not self.in_episode:
            return True  # stale
        if m["reason"] == KILLED and m["agent"] == self.id:
            self.scripted_kill(h)
        if self.stall and h["tick"] >= self.stall[0]:
            log.warning("scripted stall (faults.processes): %s s of wall time at episode %d tick %d",
                        self.stall[1], h["episode"], h["tick"])
            time.sleep(self.stall[1])
            self.stall = None
        try:
            d = self.brain.decide(m)
        except uavcov.dds.BadSample as e:
            self.refuse(self.requests, participant, WORLD, str(e))
            return True
        self.place = (h["episode"], h["tick"])
        d["header"] = self.stamp(self.run, self.episode, h["tick"])
        d["round"] = m["round"]
        self.decisions.write(self.types.encode(M + "GammaDecision", d))
        return True

    def scripted_kill(self, h):
        log.warning("scripted kill (faults.processes): agent %d ends itself at episode %d tick %d",
                    self.id, h["episode"], h["tick"])
        self.place = (h["episode"], h["tick"])
        write_exit_record(self, 128 + signal.SIGKILL, "scripted-kill", f"faults.processes kills agent {self.id}")
        logging.shutdown()
        os.kill(os.getpid(), signal.SIGKILL)

    # --- MC-Q's (5.2) over the ξ topics: every question of an update out at once, then the
    #     answers, matched by query number; meanwhile this agent answers its neighbours ---
    def ask(self, neighbours, episode, tick, key, action, reward):
        asked = {}
        for j in neighbours:
            self.queries += 1
            asked[self.queries] = j
            self.xi_query[j].write(self.types.encode(M + "XiQuery", {
                "header": self.stamp(self.run, 0, tick), "to": j, "query": self.queries, "learner_episode": episode,
                "learner_tick": tick, "key": key, "action": action, "reward": reward}))
        got = {}
        t0 = time.monotonic()
        while len(got) < len(neighbours):
            for m, participant, bound in self.admitted(self.xi_answers, "XiAnswer", self.others):
                if not bound:
                    self.refuse(self.xi_answers, participant, m["header"]["sender"], "not an agent of this run")
                    continue
                if m["to"] != self.id or m["xi"] != m["xi"] or m["xi"] in (float("inf"), float("-inf")):
                    self.refuse(self.xi_answers, participant, m["header"]["sender"],
                                f"a ξ answer addressed to agent {m['to']}, or ξ not a finite number")
                    continue
                j = asked.get(m["query"])
                if j is None or m["query"] in got:
                    continue
                if m["header"]["sender"] != j:  # only the neighbour asked answers its question
                    self.refuse(self.xi_answers, participant, m["header"]["sender"], f"not the answer of agent {j}")
                    continue
                got[m["query"]] = (bool(m["experienced"]), m["xi"])
            if len(got) == len(neighbours):
                break
            self.serve_queries()
            for q, j in asked.items():  # a neighbour whose process is gone will not answer
                if q not in got and self.bus.gone(self.members[2 + j]):
                    if j not in self.gone_warned:
                        self.gone_warned.add(j)
                        log.warning("agent %d is gone (its participant's lease lapsed): its experience is counted as "
                                    "not experienced while it is", j)
                    got[q] = (False, 0.0)
            if len(got) < len(neighbours) and time.monotonic() - t0 > self.deadline:
                silent = ", ".join(f"agent {j}" for q, j in asked.items() if q not in got)
                log.warning("%s did not answer the ξ queries of this update within network.deadline: counted as not "
                            "experienced", silent)
                for q in asked:
                    got.setdefault(q, (False, 0.0))
                break
            self.bus.wait(0.05)
        return [got[q] for q in asked]

    def serve_queries(self):
        if not self.mcq:
            return
        for q, participant, bound in self.admitted(self.xi_queries, "XiQuery", self.others):
            asker = q["header"]["sender"]
            if not bound:
                continue  # before this agent's run: nobody of it can ask yet
            if q["to"] != self.id:
                self.refuse(self.xi_queries, participant, asker, f"a ξ query addressed to agent {q['to']}")
                continue
            try:
                experienced, xi = self.brain.xi_at(q["learner_episode"], q["learner_tick"], q["key"], q["action"],
                                                   q["reward"])
            except uavcov.dds.BadSample as e:
                self.refuse(self.xi_queries, participant, asker, str(e))
                continue
            self.xi_answer[asker].write(self.types.encode(M + "XiAnswer", {
                "header": {"run": q["header"]["run"], "episode": 0, "tick": q["header"]["tick"], "sender": self.id},
                "to": asker, "query": q["query"], "experienced": experienced, "xi": xi}))

    # --- 5. Rewards ---
    def take_rewards(self):
        for m, participant, bound in self.admitted(self.rewards, "EpisodicReward", (COORDINATOR,)):
            if not bound:
                continue  # before our run
            if m["header"]["episode"] != self.episode or not self.in_episode:
                continue  # stale
            try:
                neighbours = self.reward_of(m)
            except ValueError as e:
                self.refuse(self.rewards, participant, COORDINATOR, str(e))
                continue
            if self.id not in m["learners"]:  # lost in this episode: it does not learn from it
                self.in_episode = False
                continue
            self.brain.learn(m["R"], m["T"], m["ticks"], neighbours[self.id])
            self.in_episode = False
            self.send_status({"header": self.stamp(self.run, self.episode, m["ticks"] - 1), "kind": STATUS_LEARNED,
                              "learned": self.brain.learned, "q_entries": self.brain.entries,
                              "q_checksum": self.brain.checksum, "rejected": json.dumps(self.rejected)[:4000]})

    def reward_of(self, m):
        for what in ("R", "T"):
            if m[what] != m[what] or m[what] in (float("inf"), float("-inf")):
                raise ValueError(f"episodic reward: {what} is not finite")
        if not 0 <= m["R"] <= self.r_ref:
            raise ValueError("episodic reward: R outside 0..r_ref")
        if not 1 <= m["ticks"] <= 2_000_001:
            raise ValueError(f"episodic reward: ticks {m['ticks']}")
        if any(a < 0 or a >= self.n for a in m["learners"]):
            raise ValueError("episodic reward: a learner that does not exist")
        flat, k, out = m["final_neighbours"], 0, []
        for _ in range(self.n):  # per agent: its count, then that many ids
            if k >= len(flat) or not 0 <= flat[k] < self.n or k + 1 + flat[k] > len(flat):
                raise ValueError("episodic reward: bad final neighbours list")
            ids = flat[k + 1:k + 1 + flat[k]]
            if any(j < 0 or j >= self.n for j in ids):
                raise ValueError("episodic reward: bad neighbour id")
            out.append(list(ids))
            k += 1 + flat[k]
        if k != len(flat):
            raise ValueError("episodic reward: final neighbours list too long")
        return out

    # --- the world's and the coordinator's heartbeats (network.deadline + 2 s) ---
    def take_heartbeats(self):
        now = time.monotonic()
        if self.looped is not None and now - self.looped > 1.0:  # this process itself was stalled
            for k in self.heard:
                self.heard[k] = now
        self.looped = now
        for m, _participant, _bound in self.admitted(self.heartbeats, "Heartbeat", (WORLD, COORDINATOR)):
            self.heard[m["header"]["sender"]] = now

    def check_heartbeats(self, doing):
        for sender, who in ((WORLD, "world"), (COORDINATOR, "coordinator")):
            if sender in self.heard and time.monotonic() - self.heard[sender] > self.deadline + 2.0:
                age = time.monotonic() - self.heard[sender]
                raise Exit(EXIT_SILENT, "silent",
                           f"no heartbeat from the {who} for {age:.1f} s (network.deadline + 2 s) while {doing}", who)

    def run_loop(self):
        log.info("agent %d (%s, protocol in Python) on domain %d: waiting for the coordinator",
                 self.id, self.args.algo, self.args.domain)
        started = time.monotonic()
        hang = uavcov.dds.hang_seconds(self.n)
        while True:
            if not self.flown:
                ready = self.bus.ready()
                if not ready:
                    self.bus.check_start(hang * (3 if self.under_way else 1))
                self.announce(ready)
            self.poll_control()
            if self.over:
                log.info("run over%s", f"; refused {sum(self.rejected.values())} samples: {json.dumps(self.rejected)}"
                         if self.rejected else "")
                return EXIT_OK
            self.take_requests()
            self.answer()
            self.take_rewards()
            self.serve_queries()
            self.take_heartbeats()
            if self.run != 0:
                self.check_heartbeats(f"in episode {self.episode}" if self.in_episode else "between episodes")
            elif time.monotonic() - started > self.discovery_timeout:
                raise Exit(EXIT_SILENT, "silent",
                           f"no run started within network.discovery_timeout = {self.discovery_timeout:g} s", "coordinator")
            self.bus.wait(0.5 if self.flown else 0.1)


def write_exit_record(agent, status, cause, message, silent="", sig=0):
    """How this process ended, as the C++ roles write it (launch reads it: docs/architecture.md)."""
    path = ARGS.exit_record
    if not path or getattr(write_exit_record, "written", False):
        return
    write_exit_record.written = True
    episode, tick = agent.place if agent else (0, -1)
    r = {"role": "agent", "pid": os.getpid(), "status": status, "cause": cause, "message": message,
         "episode": episode, "tick": tick, "id": ARGS.id}
    if silent:
        r["silent"] = silent
    if sig:
        r["signal"] = sig
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(json.dumps(r) + "\n")
    os.replace(tmp, path)


def main(argv):
    global ARGS
    ARGS = args = command_line(argv)
    level = {"trace": logging.DEBUG, "debug": logging.DEBUG, "info": logging.INFO, "warn": logging.WARNING,
             "error": logging.ERROR, "off": logging.CRITICAL + 1}.get(args.log_level, logging.INFO)
    handler = logging.FileHandler(args.log_file) if args.log_file else logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(f"[%(asctime)s.%(msecs)03d] [%(levelname)s] [agent {args.id} pid %(process)d] "
                                           "%(message)s", "%Y-%m-%d %H:%M:%S"))
    logging.basicConfig(level=level, handlers=[handler])
    stop = {"signal": 0}

    def on_signal(sig, _frame):
        stop["signal"] = sig
        raise Exit(128 + sig, "stopped", f"stopped by {signal.strsignal(sig)}")

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, on_signal)
    agent = None
    try:
        overrides = list(args.set) + (["security.enabled=false"] if args.insecure else [])
        scenario = uavcov.Scenario(args.scenario, overrides, args.seed)
        values = scenario.values()
        if values["security.enabled"] in ("true", True) and not values["security.dir"]:
            raise Exit(EXIT_BAD_INPUT, "bad-input", "security is on by default (security.enabled): give --set "
                       "security.dir=DIR or --insecure (docs/security.md)")
        if not 0 <= args.id < int(values["agents.count"]):
            raise Exit(EXIT_BAD_INPUT, "bad-input",
                       f"--id: agent {args.id} does not exist (agents.count = {values['agents.count']})")
        agent = Agent(args, scenario)
        status = agent.run_loop()
        write_exit_record(agent, status, "ok", "run over")
        return status
    except Exit as e:
        (log.info if e.status == EXIT_OK or e.cause == "stopped" else log.error)("%s", e)
        write_exit_record(agent, e.status, e.cause, str(e), e.silent, stop["signal"])
        return e.status
    except uavcov.dds.HandshakeStuck as e:
        # Before any run: this process starts again, as itself, with a new participant.
        if args.start_attempt >= 3:
            log.error("%s; gave up after 3 new participants", e)
            write_exit_record(agent, EXIT_FAILED, "failed", f"{e}; gave up after 3 new participants")
            return EXIT_FAILED
        log.warning("%s: starting again with a new participant (%d of 3)", e, args.start_attempt + 1)
        again = [a for k, a in enumerate(argv) if a != "--start-attempt" and (k == 0 or argv[k - 1] != "--start-attempt")]
        logging.shutdown()
        os.execv(sys.executable, [sys.executable, os.path.abspath(__file__)] + again +
                 ["--start-attempt", str(args.start_attempt + 1)])
    except (uavcov.ScenarioError, uavcov.QTableFileError, cdr.CdrError, ValueError) as e:
        log.error("%s", e)
        write_exit_record(agent, EXIT_BAD_INPUT, "bad-input", str(e))
        return EXIT_BAD_INPUT
    except Exception as e:  # noqa: BLE001 (every failure is said and recorded)
        log.exception("%s", e)
        write_exit_record(agent, EXIT_FAILED, "failed", str(e))
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
