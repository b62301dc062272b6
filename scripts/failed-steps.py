#!/usr/bin/env python3
"""Why training steps fail, from `hpdc run FILE --log LOG` on a domain made
by `hpdc gen random` with known conditions (issue #21, ninth session).

    python3 scripts/failed-steps.py FILE.hpd LOG.jsonl

Each failing step is classed by what the observed state before it says:
`effect held` (the skill's effect was already true: no change to observe),
`condition false` (the file's `pre` did not hold), or `noise undid effect`
(it held, yet the effect was not observed). It is also classed by what came
before it: `first of chain` (the step before succeeded, or none) or `after
failure` (the agent's random skill after a failed step). Chains are runs of
consecutive failing steps within an episode. Reads only the generated
format's `skill sN {` / `pre a & b` lines: not a general .hpd reader.
"""
import collections
import json
import re
import sys


def conditions(path):
    pre, cur = {}, None
    for line in open(path):
        m = re.match(r"skill (s\d+) \{", line)
        if m:
            cur = m.group(1)
            pre[cur] = []
            continue
        m = re.match(r"\s+pre\s+(.*)", line)
        if m and cur:
            pre[cur] = [t.strip() for t in m.group(1).split("&")]
        if line.startswith("}"):
            cur = None
    return pre


def main(hpd, log):
    pre = conditions(hpd)
    counts = collections.Counter()
    chains = collections.Counter()
    prev_failed, chain = False, 0
    for line in open(log):
        if line.startswith('{"kind":"episode"'):
            counts["episodes"] += 1
            if prev_failed:
                chains[chain] += 1
            prev_failed, chain = False, 0
            continue
        if not line.startswith('{"kind":"step"'):
            continue
        counts["steps"] += 1
        if '"success":true' in line:
            if prev_failed:
                chains[chain] += 1
            prev_failed, chain = False, 0
            continue
        step = json.loads(line)
        counts["failing steps"] += 1
        before = set(step["before"])
        skill = step["skill"]
        if "v" + skill[1:] in before:
            why = "effect held"
        elif not all(v in before for v in pre.get(skill, [])):
            why = "condition false"
        else:
            why = "noise undid effect"
        counts[("after failure" if prev_failed else "first of chain") + ", " + why] += 1
        prev_failed, chain = True, chain + 1
    if prev_failed:
        chains[chain] += 1
    for k in sorted(counts):
        print(f"{k}: {counts[k]}")
    n = sum(chains.values())
    if n:
        mean = sum(k * v for k, v in chains.items()) / n
        print(f"chains: {n}, mean length {mean:.2f}, longest {max(chains)}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
