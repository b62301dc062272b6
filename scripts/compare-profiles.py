#!/usr/bin/env python3
"""The README's table of the default profile against `--profile paper`.

For every shipped example and every user-style fixture domain, with known
and with learned conditions, run `hpdc run FILE --profile P --runs N --json`
(seeds 0..N-1) and print one markdown table: goals reached, mean plan
length and its ratio to the optimum (BFS, from the file's `// optimum:`
line or the table below), and, while learning, the conditions classified
right (or not identifiable from the states seen) out of those with a known
truth. Standard library only.

    python3 scripts/compare-profiles.py [--bin target/release/hpdc] [--runs 10]
"""
import argparse, json, pathlib, re, subprocess, sys, time

ROOT = pathlib.Path(__file__).resolve().parent.parent
# Optima of the shipped examples (README "Results"; random100-any by BFS).
OPTIMA = {"crafting": 13, "baking": 24, "drawer": 6, "random100-any": 3, "random100-all": 39}


def optimum(path):
    m = re.match(r"// optimum: (\d+) steps", path.read_text().splitlines()[0])
    return int(m.group(1)) if m else OPTIMA.get(path.stem)


def run(binary, path, profile, learn, runs):
    cmd = [binary, "run", str(path), "--profile", profile, "--runs", str(runs), "--json"]
    if learn:
        cmd.append("--learn-conditions")
    t = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.time() - t
    if p.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return json.loads(p.stdout), wall


def right(r):
    """(right or not identifiable, with a known truth) of one run."""
    rows = [c for c in r.get("conditions", []) if c["true"] != "?"]
    ok = 0
    for c in rows:
        cls = c.get("class")
        ok += (cls in ("right", "not_identifiable")) if cls else (c["learned"] == c["true"])
    return ok, len(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target/release/hpdc"))
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--only", help="comma-separated domain names")
    a = ap.parse_args()
    files = [ROOT / "examples" / f"{d}.hpd" for d in OPTIMA]
    files += sorted((ROOT / "tests/fixtures/domains").glob("*.hpd"))
    if a.only:
        files = [f for f in files if f.stem in a.only.split(",")]
    print("| domain (optimum) | conditions | profile | reached | plan length (× optimum) | conditions right | wall (s) |")
    print("|---|---|---|---|---|---|---|")
    for f in files:
        opt = optimum(f)
        for learn in (False, True):
            for profile in ("hpdc", "paper"):
                v, wall = run(a.bin, f, profile, learn, a.runs)
                rs = v["runs"]
                reached = sum(r["goal_reached"] for r in rs)
                mean = sum(r["plan_length"] for r in rs) / len(rs)
                ratio = f" ({mean / opt:.2f}×)" if opt else ""
                cond = "-"
                if learn:
                    ok = sum(right(r)[0] for r in rs) / len(rs)
                    n = right(rs[0])[1]
                    cond = f"{ok:.1f} / {n}"
                print(f"| {f.stem} ({opt if opt else '?'}) | {'learned' if learn else 'known'} | {profile} "
                      f"| {reached}/{len(rs)} | {mean:.1f}{ratio} | {cond} | {wall:.1f} |", flush=True)


main()
