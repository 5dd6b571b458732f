"""
What recording costs the plant per tick, with the chunks compressed (zstd) and without.

Run: .venv/bin/python bench/bench_record.py RUN [--rounds N]
Replays the messages of a recorded run (RUN: its directory or .mcap file, e.g. of a short
`biped run --compose --duration 5`) tick by tick through the plant's ``RecordWriter``, as the
plant writes them (every message of a tick at that tick's time), once with the shipped
compression and once with none, alternately for ``--rounds`` rounds. Prints per
configuration the mean cost of a tick's writes, its median, 99th percentile and worst, the
mean of the ticks that close a chunk (a flush: where compression happens), and the file's
size. Nothing here fails on a slow machine.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import tempfile
import time


def ticks_of(run) -> list:
    """Return the record's messages as [(time [ns], [(topic, bytes), ...]), ...] by tick."""
    from biped_record.reader import open_record

    ticks = {}
    for _, channel, message in open_record(run).messages(log_time_order=False):
        ticks.setdefault(message.log_time, []).append((channel.topic, message.data))
    return sorted(ticks.items())


def one_round(ticks: list, compression, out: Path) -> dict:
    """Write ``ticks`` into a new record at ``out``; return the per-tick costs [s] and size."""
    from biped_record import writer as recorder_module

    saved = recorder_module.CHUNK_COMPRESSION
    recorder_module.CHUNK_COMPRESSION = compression
    try:
        recorder = recorder_module.RecordWriter(out)
        costs, flushes = [], []
        clock = time.perf_counter
        for ns, messages in ticks:
            flushing = ns >= recorder._flush_at
            started = clock()
            for topic, data in messages:
                recorder.write_serialized(topic, data, ns)
            costs.append(clock() - started)
            if flushing:
                flushes.append(costs[-1])
        started = clock()
        assert recorder.close(), recorder.failure
        closing = clock() - started
    finally:
        recorder_module.CHUNK_COMPRESSION = saved
    return {"costs": costs, "flushes": flushes, "close": closing,
            "bytes": sum(f.stat().st_size for f in out.glob("*.mcap"))}


def describe(name: str, rounds: list) -> str:
    costs = sorted(c for r in rounds for c in r["costs"])
    flushes = [c for r in rounds for c in r["flushes"]]

    def at(q):
        return 1e6 * costs[min(int(q * len(costs)), len(costs) - 1)]
    return (f"{name:>5}: per tick mean {1e6 * statistics.fmean(costs):6.1f} us, median "
            f"{at(0.5):6.1f}, p99 {at(0.99):6.1f}, worst {1e6 * costs[-1]:7.1f}; ticks that "
            f"close a chunk {1e6 * statistics.fmean(flushes):6.1f} us mean; finalize "
            f"{1e3 * statistics.fmean(r['close'] for r in rounds):.0f} ms; "
            f"file {rounds[0]['bytes'] / 1e6:.2f} MB")


def main() -> None:
    from mcap.writer import CompressionType

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("run", help="a recorded run (directory or .mcap file)")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    ticks = ticks_of(args.run)
    print(f"{len(ticks)} ticks, {sum(len(m) for _, m in ticks)} messages")
    found = {"zstd": [], "none": []}
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.rounds):
            for name, compression in (("zstd", CompressionType.ZSTD),
                                      ("none", CompressionType.NONE)):
                found[name].append(one_round(ticks, compression,
                                             Path(scratch) / f"{name}{k}"))
    for name, rounds in found.items():
        print(describe(name, rounds))
    ratio = found["none"][0]["bytes"] / found["zstd"][0]["bytes"]
    extra = (statistics.fmean(c for r in found["zstd"] for c in r["costs"])
             - statistics.fmean(c for r in found["none"] for c in r["costs"]))
    print(f"size ratio {ratio:.2f}x; compression adds {1e6 * extra:.1f} us per tick")


if __name__ == "__main__":
    main()
