#!/usr/bin/env python3
"""Many seeds of learning conditions on crafting and the seven user-style fixtures
(README, "Session 10"): `hpdc run FILE --learn-conditions --runs N --json` per file,
two at a time, then one table (reached, mean plan of the reached runs, right or not
identifiable per run, wrong (settled and wrong), mean training episodes).

    python3 scripts/h300.py BIN TAG N [extra hpdc args, e.g. --seed 300]
    ONLY=shed,lab python3 scripts/h300.py ...   (a subset)

Writes target/h300/TAG.json. Standard library only."""
import json, subprocess, sys, pathlib, concurrent.futures as cf, statistics as st
ROOT = pathlib.Path(__file__).resolve().parent.parent
binp, tag, n = sys.argv[1], sys.argv[2], int(sys.argv[3]); extra = sys.argv[4:]
files = ['examples/crafting.hpd'] + sorted(str(p.relative_to(ROOT)) for p in (ROOT/'tests/fixtures/domains').glob('*.hpd'))
import os
if os.environ.get('ONLY'): files = [f for f in files if any(o in f for o in os.environ['ONLY'].split(','))]
def one(f):
    p = subprocess.run([binp, 'run', f, '--learn-conditions', '--runs', str(n), '--json', '-q'] + extra, capture_output=True, text=True, cwd=ROOT)
    return f, json.loads(p.stdout)
out = {}
with cf.ThreadPoolExecutor(2) as ex:
    for f, d in ex.map(one, files): out[f] = d
(ROOT/'target/h300').mkdir(parents=True, exist_ok=True)
json.dump(out, open(ROOT/f'target/h300/{tag}.json', 'w'))
tot = dict(reached=0, runs=0, ok=0, known=0, wrong=0, wrongs=0)
print(f'| domain | reached | plan | right+ni/run | wrong(settled) | episodes |')
for f, d in out.items():
    rs = d['runs']; reached = [r for r in rs if r['goal_reached']]
    plan = st.mean(r['plan_length'] for r in reached) if reached else float('nan')
    ok = sum(r['condition_classes'].get('right', 0) + r['condition_classes'].get('not_identifiable', 0) for r in rs)
    known = sum(sum(r['condition_classes'].values()) for r in rs)
    wrong = sum(1 for r in rs for c in r['conditions'] if c.get('class') == 'wrong' and c.get('settled'))
    wr = sum(r['condition_classes'].get('wrong', 0) for r in rs)
    ep = st.mean(r['train_episodes'] for r in rs)
    name = pathlib.Path(f).stem
    print(f'| {name} | {len(reached)} | {plan:.2f} | {ok/len(rs):.2f}/{known/len(rs):.0f} | {wr} ({wrong}) | {ep:.1f} |')
    tot['reached'] += len(reached); tot['runs'] += len(rs)
    if 'crafting' not in f: tot['ok'] += ok; tot['known'] += known
    tot['wrong'] += wrong
print(f"reached {tot['reached']}/{tot['runs']}, fixtures right+ni {100*tot['ok']/max(1,tot['known']):.1f}%, settled-wrong {tot['wrong']}")
