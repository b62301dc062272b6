#!/usr/bin/env python3
"""A domain file with its curriculum cut to the first K goals, the K-th the goal
(docs/performance.md, "Issue #21, eleventh session": the fixed 20-goal workload
at 1,000 variables). Reads a file as `hpdc gen random` writes it: a
`curriculum { ... }` block followed by `goal VAR` at the end.

    python3 scripts/cut-curriculum.py IN.hpd K OUT.hpd

Standard library only."""
import re, sys
src, k, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
text = open(src).read()
m = re.search(r'curriculum \{(.*?)\}\s*goal\s+(\S+)\s*$', text, re.S)
if not m:
    sys.exit(f'{src}: no `curriculum {{ ... }}` followed by `goal` at the end')
goals = [g.strip() for g in m.group(1).replace('\n', ' ').split(',') if g.strip()]
if not 1 <= k <= len(goals):
    sys.exit(f'{src}: K must be 1..{len(goals)}')
keep, lines, line = goals[:k], [], '   '
for g in keep:
    if len(line) + len(g) + 2 > 79:
        lines.append(line)
        line = '   '
    line += ' ' + g + ','
lines.append(line)
open(out, 'w').write(text[:m.start()] + 'curriculum {\n' + '\n'.join(lines) + '\n}\ngoal ' + keep[-1] + '\n')
