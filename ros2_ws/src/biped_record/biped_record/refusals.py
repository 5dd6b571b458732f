"""What a node refused, per topic, as a status value: the nodes write it, the summary reads it."""
from __future__ import annotations


def refused_text(refused: dict) -> str:
    """Write topic -> count as '/joint_commands 5000, /leader/wrench 3' ('' for none)."""
    return ", ".join(f"{topic} {count}" for topic, count in sorted(refused.items()))


def read_refused(text: str) -> dict:
    """Read what :func:`refused_text` wrote: topic -> count."""
    return {topic: int(count) for topic, _, count in
            (item.rpartition(" ") for item in text.split(", ") if item)}
