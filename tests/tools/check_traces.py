#!/usr/bin/env python3
"""Independent replay checker for MRTA decision traces.

Replays every trace line through the rules of docs/rules.md ("paper" or
"authors-code"), dynamic missions (releases, losses, waiting) included, and checks robot
order, feasibility, the end of the mission and the outcome (completed, distance, cost).
Written from the spec alone, standard library only.

Usage: check_traces.py --data SCENARIOS.jsonl --trace TRACE.jsonl [--robots R]
  --robots R  fleet size for trace lines without a "robots" field (default: the
              scenario's fleet.robots); a line's own "robots" field always wins.
Exit: 0 all traces pass, 1 some fail, 2 bad usage or input.
"""
import argparse
import json
import math
import sys

TOL = 1e-9  # distance and cost tolerance (absolute)
RULES = ("paper", "authors-code")


class BadInput(Exception):
    """Malformed usage or input: exit 2."""


class RuleError(Exception):
    """A trace that breaks a rule; the message says at which decision."""


def read_jsonl(path):
    """[(line number, object)] for the non-empty lines of a JSON-lines file."""
    try:
        with open(path) as f:
            return [(no, json.loads(text)) for no, text in enumerate(f, 1) if text.strip()]
    except OSError as e:
        raise BadInput(f"cannot read {path}: {e.strerror}")
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}: bad JSON at line {e.lineno}: {e.msg}")


def replay(sc, rules, robots, decisions):
    """Replays `decisions`; returns (completed, distance, cost) or raises RuleError."""
    paper = rules == "paper"
    pts = [tuple(sc["depot"])] + [(t["x"], t["y"]) for t in sc["tasks"]]
    deadline = [None] + [t["deadline"] for t in sc["tasks"]]
    # Dynamic missions: "task k may have a release time rel_k (default 0)"; "a scenario
    # may list losses (robot r, time tau_r)".
    release = [0.0] + [t.get("release", 0.0) for t in sc["tasks"]]
    loss_at = [math.inf] * robots
    for loss in sc.get("losses", []):
        if not 0 <= loss["robot"] < robots:
            raise ValueError(f"loss of robot {loss['robot']}, fleet of {robots}")
        loss_at[loss["robot"]] = loss["time"]
    n = len(pts) - 1
    range_full, capacity, speed = (sc["fleet"][k] for k in ("range", "capacity", "speed"))

    def d(a, b):  # "Distances are Euclidean"
        dx, dy = pts[a][0] - pts[b][0], pts[a][1] - pts[b][1]
        return math.sqrt(dx * dx + dy * dy)

    # "A task whose round trip from the depot exceeds the full range can never be
    # served: it counts as missed from the start" -> marked visited, never active.
    visited = [True] + [not range_full >= 2 * d(k, 0) for k in range(1, n + 1)]
    done_ok = [False] * (n + 1)  # visited in time (a completion a loss may undo)
    # "All robots arrive at the depot at t = 0", with full range and payload.
    pos, arr, flown = [0] * robots, [0.0] * robots, [0.0] * robots
    rng, load = [range_full] * robots, [capacity] * robots
    lost, waiting = [False] * robots, [False] * robots
    frm, dep = [0] * robots, [0.0] * robots  # where and when the current leg began
    releases = sorted(k for k in range(1, n + 1) if release[k] > 0)
    releases.sort(key=lambda k: release[k])
    losses = sorted((loss_at[r], r) for r in range(robots) if loss_at[r] < math.inf)

    def known(k, now):  # "Before rel_k the task is unknown"
        return release[k] <= now

    def active(k, now):  # paper: unvisited and t_k > now; authors-code 1: expired stay
        return known(k, now) and not visited[k] and (not paper or deadline[k] > now)

    def lose(r, tau):
        """"At tau_r robot r is lost for good"; a leg in flight past tau_r is cut."""
        lost[r] = True
        waiting[r] = False
        freed = False
        if arr[r] > tau:
            leg = d(frm[r], pos[r])
            flown[r] -= leg - min(leg, speed * (tau - dep[r]))
            k = pos[r]
            if k != 0:  # "the task is unvisited again (active if t_k > tau_r)"
                visited[k] = False
                done_ok[k] = False
                freed = not paper or deadline[k] > tau
        return freed

    def next_event():
        """The next decision event after applying releases and losses up to it."""
        while True:
            deciding = [i for i in range(robots) if not lost[i] and not waiting[i]]
            # "earliest arr[r]; ties go to the lowest robot index"
            r = min(deciding, key=lambda i: (arr[i], i)) if deciding else None
            t_next = arr[r] if r is not None else math.inf
            t_ev = min([release[k] for k in releases] + [t for t, _ in losses] + [math.inf])
            if t_ev == math.inf or t_ev > t_next:
                return r, t_next
            # Events at t_ev, before a decision at t_ev. "A release and a loss that frees
            # a task are availability events"; "a waiting robot decides again at the next
            # availability event".
            avail = False
            while losses and losses[0][0] == t_ev:
                avail = lose(losses.pop(0)[1], t_ev) or avail
            while releases and release[releases[0]] == t_ev:
                k = releases.pop(0)
                avail = avail or not visited[k]
            if avail:
                for i in range(robots):
                    if waiting[i]:
                        waiting[i], arr[i] = False, t_ev

    def pending(now):
        """A task may still become active: a release to come, or a robot to be lost
        later flying to a task it reaches after its loss, with t_k still ahead then."""
        if releases:
            return True
        return any(not lost[i] and loss_at[i] > now and pos[i] != 0 and arr[i] > loss_at[i]
                   and (not paper or deadline[pos[i]] > loss_at[i]) for i in range(robots))

    def ended(r, now):  # paper: no task active; authors-code 1: every task visited
        if r is None:   # "or when every robot is lost" (or none will decide again)
            return True
        return not any(active(k, now) for k in range(1, n + 1)) and not pending(now)

    def feasible(r, k, now):
        if k == 0:  # depot feasible unless at the depot with some task feasible
            return pos[r] != 0 or not any(feasible(r, j, now) for j in range(1, n + 1))
        return (active(k, now) and load[r] >= 1
                and rng[r] >= d(pos[r], k) + d(k, 0))

    for i, (rd, k) in enumerate(decisions):
        r, now = next_event()
        if ended(r, now):
            raise RuleError(f"decisions[{i}]: mission already ended at t={now!r}")
        if rd != r:
            raise RuleError(f"decisions[{i}]: robot {rd} decided, robot {r} is due "
                            f"at t={now!r}")
        if not (0 <= k <= n and feasible(r, k, now)):
            raise RuleError(f"decisions[{i}]: node {k} infeasible for robot {r} at node "
                            f"{pos[r]}, t={now!r}, range={rng[r]!r}, load={load[r]}")
        if k == 0 and pos[r] == 0:  # "choosing the depot there means waiting"
            waiting[r] = True
            continue
        # Transition: leg, arrival, distance flown; range -= leg on every leg.
        leg = d(pos[r], k)
        frm[r], dep[r] = pos[r], now
        arr[r] = now + leg / speed
        flown[r] += leg
        rng[r] -= leg
        pos[r] = k
        if k == 0:  # depot refills range and payload (applied now: next used on arrival)
            rng[r], load[r] = range_full, capacity
        else:  # visited; completed iff arrival < t_k (strict), payload only then
            visited[k] = True
            if arr[r] < deadline[k]:
                done_ok[k] = True
                load[r] -= 1

    r, now = next_event()
    if not ended(r, now):
        left = sum(active(k, now) for k in range(1, n + 1))
        raise RuleError(f"after all {len(decisions)} decisions: mission not ended, "
                        f"robot {r} due at t={now!r}, {left} task(s) still active")
    completed = sum(done_ok)
    distance = sum(flown)
    if paper:  # "Every robot then flies home" (not the lost); authors-code 2 drops these legs
        distance += sum(d(pos[i], 0) for i in range(robots) if not lost[i])
    # Cost: r = (N - N_success)/N, d_r = D/(sqrt(2) N); J = r if a task is missed, else
    # -exp(-d_r^2) (paper) or -exp(-d_r) (authors-code 3).
    r_miss, d_r = (n - completed) / n, distance / (math.sqrt(2) * n)
    if completed < n:
        return completed, distance, r_miss
    return completed, distance, -math.exp(-d_r ** 2) if paper else -math.exp(-d_r)


def check_line(scenarios, line, default_robots):
    """Returns a list of failure descriptions for one trace object (empty = pass)."""
    try:
        idx, rules, decisions = line["scenario"], line["rules"], line["decisions"]
        want = (line["completed"], line["distance"], line["cost"])
    except (KeyError, TypeError) as e:
        raise BadInput(f"missing field {e}")
    if rules not in RULES:
        raise BadInput(f"unknown rules {rules!r} (want paper or authors-code)")
    if not isinstance(idx, int) or not 0 <= idx < len(scenarios):
        raise BadInput(f"scenario index {idx!r} out of range 0..{len(scenarios) - 1}")
    if not isinstance(decisions, list) or not all(
            isinstance(x, list) and len(x) == 2 and all(isinstance(v, int) for v in x)
            for x in decisions):
        raise BadInput("decisions must be a list of [robot, node] integer pairs")
    sc = scenarios[idx]
    if "name" in line and line["name"] != sc.get("name"):
        return [f"name {line['name']!r} differs from scenario name {sc.get('name')!r}"]
    try:  # fleet size: the line's "robots", else --robots, else the scenario's
        robots = line.get("robots", default_robots or sc["fleet"]["robots"])
        if not isinstance(robots, int) or robots < 1 or not sc["tasks"]:
            raise ValueError("need >= 1 robot and >= 1 task")
        got = replay(sc, rules, robots, decisions)
    except RuleError as e:
        return [str(e)]
    except (KeyError, TypeError, ValueError) as e:
        raise BadInput(f"scenario {idx}: malformed ({e!r})")
    fails = [f"completed {want[0]!r} != replayed {got[0]!r}"] if got[0] != want[0] else []
    for key, w, g in (("distance", want[1], got[1]), ("cost", want[2], got[2])):
        if not (isinstance(w, (int, float)) and abs(w - g) <= TOL):  # within 1e-9
            fails.append(f"{key} {w!r} != replayed {g!r}")
    return [f"outcome after all {len(decisions)} decisions: {f}" for f in fails]


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one-line message, exit 2
        print(f"check_traces.py: {message}", file=sys.stderr)
        sys.exit(2)


def main():
    ap = Parser(description="Replay MRTA decision traces through mrta-rules.md.")
    for flag, kind in (("--data", str), ("--trace", str), ("--robots", int)):
        ap.add_argument(flag, type=kind, required=flag != "--robots")
    args = ap.parse_args()
    if args.robots is not None and args.robots < 1:
        ap.error("--robots must be >= 1")
    passed = failed = 0
    try:
        scenarios = [obj for _, obj in read_jsonl(args.data)]
        for no, line in read_jsonl(args.trace):
            where = f"{args.trace}:{no}"
            try:
                fails = check_line(scenarios, line, args.robots)
            except BadInput as e:
                raise BadInput(f"{where}: {e}")
            if fails:
                failed += 1
                print(f"{where}: scenario {line['scenario']}, policy "
                      f"{line.get('policy', '?')}, {line['rules']}: " + "; ".join(fails))
            else:
                passed += 1
    except BadInput as e:
        print(f"check_traces.py: {e}", file=sys.stderr)
        return 2
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
