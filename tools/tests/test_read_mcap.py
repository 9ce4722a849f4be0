#!/usr/bin/env python3
"""Test of tools/read_mcap.py on a log freshly written by Rust.

Usage: test_read_mcap.py FIXTURE_DIR, where FIXTURE_DIR was written by
``cargo run --release --example mcap_fixture -- FIXTURE_DIR`` (.ci/run does
both). Reference values: the plain-text CSV copies of the numbers the Rust
side handed to the log writer (printed with shortest round-trip digits, so
equality is exact), and the box edge and counts in fixture.json.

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


def main(fixture_dir):
    log = os.path.join(fixture_dir, "run.mcap")
    with open(os.path.join(fixture_dir, "fixture.json")) as f:
        fixture = json.load(f)
    edge, n = fixture["edge"], fixture["particles"]

    # /stats against the CSV, exactly.
    stats = read_mcap.read_stats(log)
    csv = np.genfromtxt(os.path.join(fixture_dir, "stats.csv"), delimiter=",", names=True)
    check("stats sample count", len(stats["time"]) == fixture["frames"],
          f"{len(stats['time'])} != {fixture['frames']}")
    for key in ("time", "temperature", "kinetic_energy"):
        check(f"stats {key} equal to the CSV", np.array_equal(stats[key], csv[key]),
              f"{stats[key]} vs {csv[key]}")
    check("stats collisions equal to the CSV",
          np.array_equal(stats["collisions"], csv["collisions"].astype(np.int64)))
    check("absent counters stay absent", "tc_collisions" not in stats)

    # Frames: count, times, sphere count, positions equal to the CSV and
    # inside the box [0, edge]^3, diameters 2 × radius.
    times = read_mcap.frame_times(log)
    check("frame count", len(times) == fixture["frames"])
    check("frame times equal the stats times", np.allclose(times, stats["time"], rtol=0, atol=1e-9),
          f"{times} vs {stats['time']}")
    for k in (0, fixture["last_frame"]):
        xyz = read_mcap.read_frame(log, k)
        expected = np.genfromtxt(os.path.join(fixture_dir, f"frame_{k}.csv"), delimiter=",",
                                 skip_header=1)
        check(f"frame {k} sphere count", xyz.shape == (n, 3), f"{xyz.shape}")
        check(f"frame {k} positions equal to the CSV bit for bit", np.array_equal(xyz, expected))
        check(f"frame {k} positions inside the box", bool(np.all((xyz >= 0) & (xyz <= edge))))
    check("last frame is index -1",
          np.array_equal(read_mcap.read_frame(log, -1), read_mcap.read_frame(log, fixture["last_frame"])))
    diameters = read_mcap.read_frame_diameters(log, 0)
    check("diameters are twice the radius", np.all(diameters == 2 * fixture["radius"]))

    # The whole file through the PyPI reader with chunk CRCs checked.
    from mcap.reader import make_reader
    with open(log, "rb") as stream:
        count = sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages())
    # 1 box + one frame and one stats sample per frame.
    check("every message reads with valid CRCs", count == 1 + 2 * fixture["frames"], f"{count}")

    metadata = read_mcap.read_metadata(log)
    check("edgas metadata has the seed", metadata.get("edgas", {}).get("seed") == "2012")
    check("time scale is read", read_mcap.ticks_per_second(log) == 1e9)

    # A killed run's log: the first two thirds of the file, no summary. The
    # reader keeps the complete chunks: a non-empty prefix of the samples.
    cut = os.path.join(fixture_dir, "cut.mcap")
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
    check("cut log: some but not all samples", 0 < m < fixture["frames"], f"{m}")
    check("cut log: samples are the CSV's first ones", np.array_equal(cut_stats["temperature"], csv["temperature"][:m]))
    check("cut log: frames are the first ones", np.array_equal(cut_times, times[: len(cut_times)]) and len(cut_times) >= m)
    check("cut log: last complete frame has every sphere", last.shape == (n, 3))

    passed = sum(RESULTS)
    failed = len(RESULTS) - passed
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: test_read_mcap.py FIXTURE_DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
