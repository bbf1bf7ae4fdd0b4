"""``bag repair IN --out OUT``: a complete, indexed copy of what a damaged bag holds.

A recorder killed mid-run leaves an MCAP file without its summary, ending inside a chunk;
mcap's own stream reader (hence Foxglove, rosbags, mcap_ros2) stops at that chunk's first byte.
:func:`repair_bag` reads the file as this package's reader does (record by record, every whole
chunk) and writes every message it holds, with the topics, schemas, type hashes, offered QoS and
the run's parameter file as stored, into a new bag that every reader opens. The recorder
finishes a chunk at least every ``recorder.flush_period`` (1 s of wall time by default), so
what is lost is at most that last second of recording (see docs/outputs.md for the measure).
An intact bag is copied whole.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import yaml

from arms_cell.bag.errors import BagError, BagTruncatedWarning
from arms_cell.bag.metadata import METADATA_FILE, load_metadata
from arms_cell.bag.reader import raw_records
from arms_cell.bag.writer import BagWriter
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode


@dataclass(frozen=True)
class Repaired:
    """What a repair copied: messages, and the last log time (ns) among them; ``damage`` says
    what was wrong with the input (empty: it was intact)."""

    messages: int
    last_log_time_ns: int | None
    damage: str


def repair_bag(source: str | os.PathLike[str], out: str | os.PathLike[str]) -> Repaired:
    """Copy every readable message of bag ``source`` into a new, closed bag ``out``."""
    source, out = Path(source), Path(out)
    custom = (load_metadata(source).get("custom_data") or {}) if (source / METADATA_FILE).is_file() else {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BagTruncatedWarning)
        topics, messages = raw_records(source, allow_truncated=True)
    damage = "; ".join(str(w.message) for w in caught if issubclass(w.category, BagTruncatedWarning))
    count, last = 0, None
    with BagWriter(out, custom_data=custom) as writer:
        for channel, schema in topics:
            if schema is None:
                raise BagError(source, f"topic '{channel.topic}' has no schema; it cannot be copied")
            offered = yaml.safe_load(channel.metadata.get("offered_qos_profiles") or "[]") or None
            writer.add_topic(channel.topic, schema.name, offered, definition=schema.data.decode("utf-8"),
                             type_hash=channel.metadata.get("topic_type_hash"))
        for channel, message in messages:
            writer.write(channel.topic, message.data, message.log_time, message.publish_time)
            count += 1
            last = message.log_time if last is None else max(last, message.log_time)
    return Repaired(count, last, damage)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bag", description="Tools for the cell's bags.")
    commands = parser.add_subparsers(dest="command", required=True)
    repair = commands.add_parser("repair", help="a complete, indexed copy of a damaged (or any) bag",
                                 description=__doc__.split("\n\n")[1])
    repair.add_argument("bag", type=Path, metavar="IN", help="the bag directory to read")
    repair.add_argument("--out", type=Path, required=True, metavar="OUT",
                        help="the new bag directory (must not hold a bag)")
    args = parser.parse_args(argv)
    try:
        repaired = repair_bag(args.bag, args.out)
    except ArmsCellError as exc:
        print(f"bag: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    last = repaired.last_log_time_ns
    until = "no message" if last is None else f"up to t = {last / 1e9:.3f} s"
    state = f"damaged ({repaired.damage})" if repaired.damage else "intact"
    print(f"bag: {args.bag} was {state}; {repaired.messages} messages ({until}) copied into {args.out}")
    return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
