#!/usr/bin/env python3
"""Test of tools/read_mcap.py on a log freshly written by a real run.

Usage: test_read_mcap.py SCENARIO OUT_DIR, where OUT_DIR holds the outputs
of ``edgas run SCENARIO --set 'output.dir="OUT_DIR"'`` (.ci/run does both;
the scenario is tools/tests/mcap_scenario.toml). Reference values come from
the run's other outputs, written by other code paths: ``timeseries.csv``
(shortest round-trip digits, so equality is exact), ``final.csv`` (the final
state), ``summary.json`` (box edge, particle count), and the scenario
(radius, frames, samples, seed).

No test framework: prints one line per check and a closing
"N passed, M failed" line; exits 1 on any failure.
"""

import json
import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import read_mcap  # noqa: E402

RESULTS = []


def check(name, condition, detail=""):
    RESULTS.append(bool(condition))
    print(f"{'ok  ' if condition else 'FAIL'} {name}{': ' + detail if detail and not condition else ''}")


def main(scenario_path, out_dir):
    import tomllib

    with open(scenario_path, "rb") as f:
        scenario = tomllib.load(f)
    log = os.path.join(out_dir, scenario["output"]["mcap"])
    with open(os.path.join(out_dir, "summary.json")) as f:
        summary = json.load(f)
    edge, n = summary["box_edge"], summary["particles"]
    frames = scenario["output"]["frames"]
    samples = scenario["run"]["samples"]

    # /stats against the run's CSV, exactly.
    stats = read_mcap.read_stats(log)
    csv = np.genfromtxt(os.path.join(out_dir, "timeseries.csv"), delimiter=",", names=True)
    check("stats sample count is run.samples", len(stats["time"]) == samples == len(csv),
          f"{len(stats['time'])} != {samples}")
    for key in ("time", "temperature", "kinetic_energy", "collisions_per_particle"):
        check(f"stats {key} equal to the CSV", np.array_equal(stats[key], csv[key]),
              f"{stats[key]} vs {csv[key]}")
    check("stats collisions equal to the CSV",
          np.array_equal(stats["collisions"], csv["collisions"].astype(np.int64)))
    check("absent counters stay absent", "tc_collisions" not in stats)

    # Frames: count, times, sphere count, positions inside the box [0, edge]^3,
    # the last frame equal to the final state, diameters 2 × radius.
    times = read_mcap.frame_times(log)
    check("frame count is output.frames", len(times) == frames, f"{len(times)}")
    # frames == samples: in a run on collisions both fall on the same
    # collisions, so their times agree to the log's 1 ns resolution.
    check("frame times equal the stats times", np.allclose(times, stats["time"], rtol=0, atol=1e-9),
          f"{times} vs {stats['time']}")
    for k in (0, frames - 1):
        xyz = read_mcap.read_frame(log, k)
        check(f"frame {k} sphere count", xyz.shape == (n, 3), f"{xyz.shape}")
        check(f"frame {k} positions inside the box", bool(np.all((xyz >= 0) & (xyz <= edge))))
    final = np.genfromtxt(os.path.join(out_dir, "final.csv"), delimiter=",", skip_header=1)[:, :3]
    check("last frame equals the final state bit for bit",
          np.array_equal(read_mcap.read_frame(log, -1), final))
    check("last frame is index -1",
          np.array_equal(read_mcap.read_frame(log, -1), read_mcap.read_frame(log, frames - 1)))
    diameters = read_mcap.read_frame_diameters(log, 0)
    check("diameters are twice the radius",
          np.all(diameters == 2 * scenario["species"]["radius"]))

    # The whole file through the PyPI reader with chunk CRCs checked.
    from mcap.reader import make_reader
    with open(log, "rb") as stream:
        count = sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages())
    # 1 box + the frames + the stats samples (no collisions sampled).
    check("every message reads with valid CRCs", count == 1 + frames + samples, f"{count}")

    metadata = read_mcap.read_metadata(log)
    check("edgas metadata has the seed",
          metadata.get("edgas", {}).get("seed") == str(scenario["scene"]["seed"]))
    check("time scale is read", read_mcap.ticks_per_second(log) == 1e9)

    # A killed run's log: the first two thirds of the file, no summary. The
    # reader keeps the complete chunks: a non-empty prefix of the samples.
    cut = os.path.join(out_dir, "cut.mcap")
    with open(log, "rb") as f:
        data = f.read()
    with open(cut, "wb") as f:
        f.write(data[: len(data) * 2 // 3])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cut_stats = read_mcap.read_stats(cut)
        cut_times = read_mcap.frame_times(cut)
        last = read_mcap.read_frame(cut, -1)
    m = len(cut_stats["time"])
    check("cut log: a warning says it was not closed", any("not closed" in str(w.message) for w in caught))
    check("cut log: some but not all samples", 0 < m < samples, f"{m}")
    check("cut log: samples are the CSV's first ones", np.array_equal(cut_stats["temperature"], csv["temperature"][:m]))
    check("cut log: frames are the first ones", np.array_equal(cut_times, times[: len(cut_times)]) and len(cut_times) >= m)
    check("cut log: last complete frame has every sphere", last.shape == (n, 3))

    passed = sum(RESULTS)
    failed = len(RESULTS) - passed
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print("usage: test_read_mcap.py SCENARIO OUT_DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
