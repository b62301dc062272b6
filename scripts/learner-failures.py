#!/usr/bin/env python3
"""Why training steps fail (issue #21, thirteenth session), from a step log:

    hpdc run FILE --learn-conditions --json --log LOG.jsonl > OUT.json
    python3 scripts/learner-failures.py LOG.jsonl

Replays the log's `phase: train` steps and prints: episodes, steps, failed
steps; each failure by what the agent could have known (the skill had
succeeded before; never seen succeed and this the first try; never seen
succeed and the state inside one of its failures, or the same state); and
for the steps of skills never seen succeed that had failed before, the
success rate by how many variables true in the state (outside the skill's
effect) were true in none of its failures. Assumes the generated domains'
naming (skill sK sets vK) for the effect. Standard library only."""
import collections, json, sys

steps = failed = 0
episodes = set()
ready, fails, union = set(), collections.defaultdict(list), collections.defaultdict(set)
kind = collections.Counter()
novelty = collections.defaultdict(lambda: [0, 0])
firsts = 0
for line in open(sys.argv[1]):
    x = json.loads(line)
    if x.get('kind') != 'step' or x.get('phase') != 'train':
        continue
    steps += 1
    episodes.add(x['episode'])
    k, ok = x['skill'], x['success']
    s = frozenset(x['before']) - {'v' + k[1:]}
    if k in ready:
        kind['had succeeded: ' + ('success' if ok else 'failure')] += 1
    else:
        if not fails[k]:
            kind['never succeeded, first try: ' + ('success' if ok else 'failure')] += 1
        else:
            inside = any(s <= f for f in fails[k])
            same = s in fails[k]
            tag = 'same state' if same else ('inside a failure' if inside else 'outside every failure')
            kind[f'never succeeded, {tag}: ' + ('success' if ok else 'failure')] += 1
            b = min(len(s - union[k]) // 10 * 10, 100)
            novelty[b][ok] += 1
        if ok:
            ready.add(k)
            firsts += 1
        else:
            fails[k].append(s)
            union[k] |= s
    failed += not ok
print(f'episodes {len(episodes)}, training steps {steps}, failed {failed}, first successes {firsts}')
for k, v in sorted(kind.items()):
    print(f'  {k}: {v}')
print('never succeeded, tried before: success rate by variables true in none of its failures')
for b, (f, o) in sorted(novelty.items()):
    print(f'  {b:>3}{"+" if b == 100 else "-" + str(b + 9)}: {o} of {o + f} ({100 * o / (o + f):.1f}%)')
