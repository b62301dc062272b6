#!/usr/bin/env python3
"""Cut a domain file's curriculum to its first N goals; the N-th becomes the goal.

    python3 scripts/cut-curriculum.py FILE N > OUT
    python3 scripts/cut-curriculum.py FILE N OUT

The fixed 20-goal workload at 1,000 variables (issue #21, eleventh session):
    hpdc gen random --vars 1000 --seed 5 > r1000.hpd
    python3 scripts/cut-curriculum.py r1000.hpd 20 r1000-g20.hpd

The fixed 100,000-variable workload of issue #21 (sessions 9-11):
    hpdc gen random --vars 100000 --seed 5 > r100000.hpd
    python3 scripts/cut-curriculum.py r100000.hpd 10000 > r100000-c10000.hpd
    hpdc run r100000-c10000.hpd --max-steps 3000
Everything before the `curriculum {` block is copied as is; the block is written one goal a line, then the goal.
"""
import re
import sys


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    text = open(sys.argv[1]).read()
    n = int(sys.argv[2])
    m = re.search(r"^curriculum \{\n(.*?)^\}\n", text, re.S | re.M)
    if not m:
        sys.exit("no curriculum block")
    goals = [g.strip() for g in m.group(1).replace("\n", " ").split(",") if g.strip()]
    if not 0 < n <= len(goals):
        sys.exit(f"N must be in 1..{len(goals)}")
    kept = goals[:n]
    out = text[: m.start()] + "curriculum {\n" + "".join(f"    {g},\n" for g in kept) + "}\n\n"
    out += f"goal {kept[-1]}\n"
    if len(sys.argv) == 4:
        open(sys.argv[3], "w").write(out)
    else:
        sys.stdout.write(out)


if __name__ == "__main__":
    main()
