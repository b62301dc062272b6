#!/usr/bin/env python3
"""How much of a test plan is spent where noise left the goal unreachable
(issue #17, eleventh session).

    python3 scripts/dead-ends.py BIN FILE.hpd FIRST_SEED N [extra hpdc args]

Runs `BIN run FILE --learn-conditions --seed S --log L` for S in
FIRST_SEED .. FIRST_SEED+N-1 (two at a time), and classes every test step by
the state it started in: a *dead end* when no sequence of the file's
primitive skills reaches the goal from there in the noise-free dynamics
(breadth-first search, `tests/fixtures/domains/bfs.py`; shed: the axe
flipped out of its rack while not held). Only noise can leave a dead end,
so no planner or learner can shorten the steps spent there. Prints, per
seed and in total, the test steps, the steps in dead ends, and the mean
without them. Standard library only; reads the subset of .hpd bfs.py reads.
"""
import concurrent.futures as cf
import json
import pathlib
import subprocess
import sys
import tempfile
from collections import deque

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests/fixtures/domains"))
import bfs  # noqa: E402


def compile_domain(dom):
    idx = {v: i for i, v in enumerate(dom["vars"])}
    acts = [(pre, on, off) for _, pre, on, off in bfs.actions(dom, idx)]
    return idx, acts, bfs.compile_cond(dom["goal"], idx)


def reaches(s0, acts, goal, memo):
    """Whether the goal is reachable from s0 (memo: state -> bool)."""
    if s0 in memo:
        return memo[s0]
    seen, q = {s0}, deque([s0])
    found = False
    while q:
        s = q.popleft()
        if goal(s):
            found = True
            break
        for pre, on, off in acts:
            if pre(s):
                t = (s | on) & ~off
                if t not in seen:
                    seen.add(t)
                    q.append(t)
    # Every state searched reaches the goal iff s0 does only when found is
    # false (then none of them does); cache the negative ones wholesale.
    if not found:
        for s in seen:
            memo[s] = False
    memo[s0] = found
    return found


def main(argv):
    binp, path, first, n = argv[1], argv[2], int(argv[3]), int(argv[4])
    extra = argv[5:]
    dom = bfs.parse(open(path, encoding="utf-8").read())
    idx, acts, goal = compile_domain(dom)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="dead-ends-"))

    def one(seed):
        log = tmp / f"{seed}.jsonl"
        # Exit 3: the test goal was not reached (its steps still count).
        p = subprocess.run(
            [binp, "run", path, "--learn-conditions", "--seed", str(seed), "--log", str(log), "-q"] + extra,
            capture_output=True, cwd=ROOT)
        if p.returncode not in (0, 3):
            raise SystemExit(f"seed {seed}: exit {p.returncode}: {p.stderr.decode()[:500]}")
        return seed, [json.loads(line) for line in open(log)]

    memo, rows = {}, []
    with cf.ThreadPoolExecutor(2) as ex:
        for seed, events in ex.map(one, range(first, first + n)):
            steps = [e for e in events if e["kind"] == "step" and e["phase"] != "train"]
            dead = 0
            for e in steps:
                s = sum(1 << idx[v] for v in e["before"])
                dead += not reaches(s, acts, goal, memo)
            rows.append((seed, len(steps), dead))
    print("| seed | test steps | in dead ends |")
    print("| --- | ---: | ---: |")
    for seed, steps, dead in rows:
        print(f"| {seed} | {steps} | {dead} |")
    total = sum(r[1] for r in rows)
    dead = sum(r[2] for r in rows)
    print(f"mean test steps {total / n:.2f}; in dead ends {dead} of {total}; "
          f"mean without them {(total - dead) / n:.2f}")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
