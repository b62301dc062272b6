"""Independent PDDL tools for hpdc's tests (run in the test-only venv that
.ci/pddl-env makes): the Unified Planning framework's PDDL/HDDL reader and
sequential plan validator, and Fast Downward (lama-first) from
up-fast-downward. Nothing here is hpdc's code: it is the referee.

    tool.py validate DOMAIN PROBLEM PLAN   -> "valid N" | "invalid: reason" (exit 1)
    tool.py fd DOMAIN PROBLEM              -> "plan N SECONDS" | "noplan SECONDS" (exit 1)
    tool.py hddl DOMAIN PROBLEM            -> "tasks T methods M actions A"
"""
import os
import subprocess
import sys
import tempfile
import time

import unified_planning.shortcuts as ups
from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLReader

ups.get_environment().credits_stream = None


def validate(domain, problem, plan):
    reader = PDDLReader()
    p = reader.parse_problem(domain, problem)
    pl = reader.parse_plan(p, plan)
    with ups.PlanValidator(name="sequential_plan_validator") as v:
        r = v.validate(p, pl)
    if r.status == ValidationResultStatus.VALID:
        print(f"valid {len(pl.actions)}")
        return 0
    print(f"invalid: {r.reason} {r.inapplicable_action}")
    return 1


def fd(domain, problem):
    import importlib.resources

    fdpy = importlib.resources.files("up_fast_downward").joinpath("downward/fast-downward.py")
    with tempfile.TemporaryDirectory() as tmp:
        plan = os.path.join(tmp, "plan")
        t = time.monotonic()
        r = subprocess.run(
            [sys.executable, str(fdpy), "--alias", "lama-first", "--plan-file", plan,
             os.path.abspath(domain), os.path.abspath(problem)],
            cwd=tmp, capture_output=True, text=True,
        )
        dt = time.monotonic() - t
        if r.returncode != 0 or not os.path.exists(plan):
            print(f"noplan {dt:.3f}")
            return 1
        steps = [l for l in open(plan) if l.startswith("(")]
        print(f"plan {len(steps)} {dt:.3f}")
        return 0


def hddl(domain, problem):
    p = PDDLReader().parse_problem(domain, problem)
    print(f"tasks {len(p.tasks)} methods {len(p.methods)} actions {len(p.actions)}")
    return 0


if __name__ == "__main__":
    cmd, *args = sys.argv[1:]
    sys.exit({"validate": validate, "fd": fd, "hddl": hddl}[cmd](*args))
