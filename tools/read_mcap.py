#!/usr/bin/env python3
"""Read an edgas MCAP trajectory log into numpy arrays.

Needs the PyPI packages ``mcap``, ``mcap-protobuf-support`` and ``numpy``
(versions pinned in .ci/run)::

    import read_mcap                                  # tools/ on sys.path
    stats = read_mcap.read_stats("run.mcap")          # dict of 1-D arrays
    xyz = read_mcap.read_frame("run.mcap", -1)        # (N, 3) positions, m

Log format (README, "MCAP trajectory logs"): ``/spheres`` holds
``foxglove.SceneUpdate`` frames with one entity ``gas`` whose spheres are
the particles (positions as f64); ``/stats`` holds JSON samples; the
``edgas`` metadata record gives ``log_time_per_simulated_second``.

A log that was never closed (killed run: no summary, no end magic) is read
as far as its last complete chunk with a warning, instead of failing.

Run as a script it prints a short summary: ``python3 read_mcap.py run.mcap``.
"""

from __future__ import annotations

import json
import sys
import warnings
from typing import Dict, Iterator, List, Tuple

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

MAGIC = b"\x89MCAP0\r\n"

STATS_FLOATS = ("time", "temperature", "kinetic_energy", "collisions_per_particle")
STATS_COUNTERS = ("collisions",)
OPTIONAL_COUNTERS = ("tc_collisions", "contact_conflicts")


def is_closed(path: str) -> bool:
    """Whether the log ends with the MCAP magic, as a closed log does."""
    with open(path, "rb") as stream:
        stream.seek(0, 2)
        size = stream.tell()
        if size < 16:
            return False
        stream.seek(size - 8)
        return stream.read(8) == MAGIC


def _stream_records(path: str) -> Iterator[object]:
    """The records of an unclosed log up to its last complete one."""
    warnings.warn(f"{path} was not closed (killed run?): reading its complete chunks only")
    with open(path, "rb") as stream:
        try:
            yield from StreamReader(stream).records
        except McapError:
            return


def _messages(path: str, topic: str) -> Iterator[Tuple[object, object, Message]]:
    """(schema, channel, message) of every message on ``topic``, in log order."""
    if is_closed(path):
        with open(path, "rb") as stream:
            yield from make_reader(stream).iter_messages(topics=[topic])
        return
    schemas, channels = {}, {}
    for record in _stream_records(path):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is not None and channel.topic == topic:
                yield schemas.get(channel.schema_id), channel, record


def read_metadata(path: str) -> Dict[str, Dict[str, str]]:
    """Every metadata record of the log, by name (e.g. ``edgas``)."""
    if is_closed(path):
        with open(path, "rb") as stream:
            return {m.name: dict(m.metadata) for m in make_reader(stream).iter_metadata()}
    return {r.name: dict(r.metadata) for r in _stream_records(path) if isinstance(r, Metadata)}


def ticks_per_second(path: str) -> float:
    """Log ticks per simulated second (10^9 unless the run needed another scale)."""
    text = read_metadata(path).get("edgas", {}).get("log_time_per_simulated_second", "1e9")
    return float(text)


def read_stats(path: str) -> Dict[str, np.ndarray]:
    """The ``/stats`` samples as arrays: float64 for time (s), temperature,
    kinetic_energy (J) and collisions_per_particle; int64 for collisions;
    the optional counters (tc_collisions, contact_conflicts) as float64 with
    NaN where a sample lacks them, only if some sample has them."""
    records: List[dict] = [json.loads(m.data) for _s, _c, m in _messages(path, "/stats")]
    out: Dict[str, np.ndarray] = {}
    for key in STATS_FLOATS:
        out[key] = np.array([r[key] for r in records], dtype=np.float64)
    for key in STATS_COUNTERS:
        out[key] = np.array([r[key] for r in records], dtype=np.int64)
    for key in OPTIONAL_COUNTERS:
        if any(key in r for r in records):
            out[key] = np.array([r.get(key, np.nan) for r in records], dtype=np.float64)
    return out


def frame_times(path: str) -> np.ndarray:
    """Simulated time (s) of every ``/spheres`` frame, from the log times."""
    scale = ticks_per_second(path)
    times = [m.log_time for _s, _c, m in _messages(path, "/spheres")]
    return np.array(times, dtype=np.float64) / scale


def read_frame(path: str, index: int = -1) -> np.ndarray:
    """Positions (m) of every particle in ``/spheres`` frame ``index``
    (Python indexing: -1 is the last frame) as an (N, 3) float64 array."""
    return _decode_frame(path, index)[0]


def read_frame_diameters(path: str, index: int = -1) -> np.ndarray:
    """Diameters (m) of every particle in frame ``index``, shape (N,)."""
    return _decode_frame(path, index)[1]


def _decode_frame(path: str, index: int):
    frames = []
    for k, frame in enumerate(_messages(path, "/spheres")):
        frames.append(frame)
        if k == index:
            break
    if not frames:
        raise ValueError(f"{path}: no /spheres frames")
    try:
        schema, channel, message = frames[index if index < 0 else min(index, len(frames))]
    except IndexError:
        raise IndexError(f"{path}: frame {index} does not exist ({len(frames)} frames)") from None
    decode = DecoderFactory().decoder_for(channel.message_encoding, schema)
    if decode is None:
        raise ValueError(f"{path}: /spheres is not protobuf foxglove.SceneUpdate")
    update = decode(message.data)
    gas = [e for e in update.entities if e.id == "gas"]
    if len(gas) != 1:
        raise ValueError(f"{path}: frame {index} has {len(gas)} entities called gas")
    spheres = gas[0].spheres
    positions = np.array(
        [(s.pose.position.x, s.pose.position.y, s.pose.position.z) for s in spheres],
        dtype=np.float64,
    ).reshape(len(spheres), 3)
    diameters = np.array([s.size.x for s in spheres], dtype=np.float64)
    return positions, diameters


def main(argv: List[str]) -> int:
    if len(argv) != 2:
        print("usage: read_mcap.py run.mcap", file=sys.stderr)
        return 2
    path = argv[1]
    stats = read_stats(path)
    times = frame_times(path)
    print(f"{path}: {len(times)} frames, {len(stats['time'])} stats samples")
    if len(times):
        xyz = read_frame(path, -1)
        print(f"last frame at t = {times[-1]} s: {xyz.shape[0]} particles")
    if len(stats["time"]):
        print(f"temperature {stats['temperature'][0]} -> {stats['temperature'][-1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
