#!/usr/bin/env python3
"""The coffee robot's world, for examples/env/coffee.hpd.

An environment for hpdc written only from its protocol (docs/environment.md):
JSON objects, one per line, on standard input (requests) and standard output
(replies); logs go to standard error. Python 3, standard library only.

The rules below are this world's own; the domain file states none of them
(its skills are `pre ?`), so hpdc has to learn them:

- grinding needs beans and uses them up;
- brewing needs water, ground coffee and a cup, uses the water and the
  ground coffee, and is flaky: a quarter of the time nothing happens;
- milk is poured into a cup; frothing needs milk;
- a latte needs coffee and frothed milk.

Usage: coffee.py [--seed N]   (the seed of the flaky brew)
"""

import json
import random
import sys

VARIABLES = ["water", "beans", "ground", "cup", "coffee", "milk", "frothed", "latte"]

# skill: (what it needs, what it sets true, what it sets false)
RULES = {
    "fill_kettle": (set(), {"water"}, set()),
    "fetch_beans": (set(), {"beans"}, set()),
    "grind_beans": ({"beans"}, {"ground"}, {"beans"}),
    "take_cup": (set(), {"cup"}, set()),
    "brew": ({"water", "ground", "cup"}, {"coffee"}, {"water", "ground"}),
    "pour_milk": ({"cup"}, {"milk"}, set()),
    "froth_milk": ({"milk"}, {"frothed"}, set()),
    "make_latte": ({"coffee", "frothed"}, {"latte"}, set()),
}
FLAKY = {"brew": 0.25}


def log(*words):
    print("coffee.py:", *words, file=sys.stderr, flush=True)


def reply(message):
    sys.stdout.write(json.dumps(message) + "\n")
    sys.stdout.flush()


def state_reply(state, info=None):
    message = {"state": [v for v in VARIABLES if v in state]}
    if info:
        message["info"] = info
    return message


def main():
    seed = 0
    if "--seed" in sys.argv:
        seed = int(sys.argv[sys.argv.index("--seed") + 1])
    rng = random.Random(seed)
    state = set()
    steps = 0
    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            request = json.loads(line)
        except ValueError as e:
            reply({"error": f"not JSON: {e}"})
            continue
        if "hello" in request:
            hello = request["hello"]
            missing = [v for v in VARIABLES if v not in hello.get("variables", [])]
            unknown = [s for s in hello.get("skills", []) if s not in RULES]
            if hello.get("protocol") != 1 or missing or unknown:
                reply({"error": f"not my world: protocol {hello.get('protocol')}, "
                                f"missing variables {missing}, unknown skills {unknown}"})
                continue
            log("hello from", hello.get("domain"))
            reply({"ready": True, "capabilities": ["set_state"]})
        elif "reset" in request:
            state = set()
            reply(state_reply(state))
        elif "step" in request:
            skill = request["step"]
            if skill not in RULES:
                reply({"error": f"no skill {skill!r} in this world"})
                continue
            steps += 1
            needs, sets, clears = RULES[skill]
            info = None
            if not needs <= state:
                info = {"outcome": "missing " + ", ".join(sorted(needs - state))}
            elif rng.random() < FLAKY.get(skill, 0.0):
                info = {"outcome": "flaked"}
            else:
                state = (state - clears) | sets
            reply(state_reply(state, info))
        elif "set_state" in request:
            wanted = request["set_state"]
            unknown = [v for v in wanted if v not in VARIABLES]
            if unknown:
                reply({"error": f"no variables {unknown} in this world"})
                continue
            state = set(wanted)
            reply(state_reply(state))
        elif "close" in request:
            break
        else:
            reply({"error": f"unknown request {sorted(request)}"})
    log(f"closing after {steps} steps")


if __name__ == "__main__":
    main()
