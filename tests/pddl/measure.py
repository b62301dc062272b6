"""The README's PDDL table: for every fixture problem, hpdc (release build)
`plan`, `run --no-learn-skills` and `run` (learning from the imported
curriculum), each plan checked by the independent validator, against Fast
Downward lama-first. Wall times on a shared, loaded machine: compare within
a row, not across machines.

    target/pddl-venv/bin/python tests/pddl/measure.py > /tmp/pddl-table.md
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

HPDC = "target/release/hpdc"
PY = sys.executable


def timed(cmd):
    t = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r, time.monotonic() - t


def validate(d, p, plan):
    r = subprocess.run([PY, "tests/pddl/tool.py", "validate", d, p, plan],
                       capture_output=True, text=True)
    return r.stdout.strip()


def cell(reached, d, p, plan, secs):
    if not reached:
        return f"no ({secs:.2f} s)"
    v = validate(d, p, plan)
    if not v.startswith("valid"):
        return f"INVALID {v}"
    return f"{v.split()[1]} ({secs:.2f} s)"


rows = []
tmp = tempfile.mkdtemp()
for d in sorted(glob.glob("tests/fixtures/pddl/*/domain.pddl")):
    for p in sorted(glob.glob(os.path.join(os.path.dirname(d), "p*.pddl"))):
        name = f"{os.path.basename(os.path.dirname(d))} {os.path.basename(p)[:-5]}"
        hpd = os.path.join(tmp, "x.hpd")
        plan = os.path.join(tmp, "x.plan")
        r, t_imp = timed([HPDC, "import", "pddl", d, p, "-o", hpd])
        skills = sum(1 for l in open(hpd) if l.startswith("skill "))
        r, t = timed([HPDC, "plan", hpd, "--plan-out", plan])
        plan100 = cell(r.returncode == 0, d, p, plan, t)
        r, t = timed([HPDC, "plan", hpd, "--max-steps", "1000", "--plan-out", plan])
        plan1000 = cell(r.returncode == 0, d, p, plan, t)
        r, t = timed([HPDC, "run", hpd, "--no-learn-skills", "--plan-out", plan])
        nolearn = cell(r.returncode == 0, d, p, plan, t)
        r, t = timed([HPDC, "run", hpd, "--json", "--plan-out", plan])
        learn = cell(r.returncode == 0, d, p, plan, t)
        try:
            episodes = json.loads(r.stdout)["train_episodes"]
        except Exception:
            episodes = "?"
        fd = subprocess.run([PY, "tests/pddl/tool.py", "fd", d, p], capture_output=True,
                            text=True).stdout.split()
        fdc = f"{fd[1]} ({float(fd[2]):.2f} s)" if fd and fd[0] == "plan" else "no"
        rows.append((name, skills, f"{t_imp:.2f}", plan100, plan1000, nolearn,
                     f"{learn}, {episodes} ep.", fdc))

print("| problem | skills | import s | `plan` | `plan --max-steps 1000` | "
      "`run --no-learn-skills` | `run` (curriculum) | Fast Downward lama-first |")
print("| --- | ---: | ---: | --- | --- | --- | --- | --- |")
for r in rows:
    print("| " + " | ".join(str(x) for x in r) + " |")
