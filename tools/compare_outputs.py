#!/usr/bin/env python3
"""tools/compare_outputs.py OLD_BIN NEW_BIN WORKDIR [NAME...]: run the shipped scenarios and
(reduced) studies with both binaries and compare every output file, with
wall-clock keys removed from JSON and CSV: a restructuring must leave every
one identical. NAME filters the jobs by scenario file name. Exit status 1
if any differ."""
import json, subprocess, sys, os, shutil, glob, hashlib
old, new, work = sys.argv[1:4]
CLOCK = {"wall_seconds", "cpu_seconds", "collisions_per_second", "cpu_seconds_per_replica",
         "loop_seconds", "sample_seconds", "setup_seconds", "version", "created", "host"}
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in CLOCK and not k.endswith("_seconds")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
def norm(path, root):
    text = open(path, 'rb').read()
    if path.endswith('.json'):
        return json.dumps(strip(json.loads(text.decode().replace(root, "ROOT"))), sort_keys=True)
    if path.endswith('.csv'):
        lines = text.decode().replace(root, "ROOT").splitlines()
        head = lines[0].split(',')
        keep = [i for i, h in enumerate(head) if h not in CLOCK and not h.endswith("_seconds")]
        return "\n".join(",".join(l.split(',')[i] for i in keep if i < len(l.split(','))) for l in lines)
    if path.endswith('.mcap') or path.endswith('.bin'):
        return hashlib.sha256(text).hexdigest()
    return text.decode(errors='replace').replace(root, "ROOT")
jobs = [
    ("run", "scenarios/hcs-cooling.toml", []),
    ("run", "scenarios/hcs-elastic.toml", ["--set", "run.collisions_per_particle=5"]),
    ("run", "tools/tests/mcap_scenario.toml", []),
    ("study", "scenarios/study-dashpot.toml", ["--set", "study.replicas=2", "--set", "scene.particles=4000"]),
    ("study", "scenarios/study-rubber.toml", ["--set", "study.replicas=2", "--set", "scene.particles=4000"]),
    ("study", "scenarios/study-iron.toml", ["--set", "study.replicas=2", "--set", "scene.particles=4000"]),
    ("study", "scenarios/study-dashpot-elastic.toml", ["--set", "study.replicas=2", "--set", "scene.particles=4000"]),
    ("study", "scenarios/study-rubber-elastic.toml", ["--set", "study.replicas=2", "--set", "scene.particles=4000"]),
    ("study", "scenarios/cooling-study.toml", []),
]
if len(sys.argv) > 4: jobs = [j for j in jobs if any(k in j[1] for k in sys.argv[4:])]
bad = 0
for cmd, scen, sets in jobs:
    outs = {}
    for tag, b in (("old", old), ("new", new)):
        # the same folder for both: the scenario as run (in logs) names it
        d = os.path.join(work, "run", os.path.basename(scen).replace('.toml', ''))
        shutil.rmtree(d, ignore_errors=True)
        r = subprocess.run([b, cmd, scen, "--quiet", "--set", f'output.dir="{d}"'] + sets, capture_output=True, text=True)
        if r.returncode != 0: print(tag, scen, "exit", r.returncode, r.stderr[-500:])
        files = {}
        for f in sorted(glob.glob(d + "/**/*", recursive=True)):
            if os.path.isfile(f): files[os.path.relpath(f, d)] = norm(f, d)
        outs[tag] = files
        shutil.rmtree(d, ignore_errors=True)
    a, b = outs["old"], outs["new"]
    diff = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    print(f"{scen}: {len(a)} files, {'identical' if not diff else 'DIFFER: ' + ', '.join(diff[:8])}")
    bad += bool(diff)
sys.exit(1 if bad else 0)
