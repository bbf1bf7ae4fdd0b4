"""What the live view costs the cell: the node graph's real-time factor without the viewer, and
with it (``cell --view``) and one client subscribed to every channel it advertises, on the
same configuration, interleaved (without, with; then with, without; ...) so that the machine's
drift falls on both alike. Each run's figure is the sim's own real-time factor while stepping
(summary.json's ``stepping_real_time_factor``: start-up excluded) and the launcher's over the
whole run; then the medians, their ratio (with / without) and the spread of the runs without
the view (max / min), which the ratio is to be read against.

The client (test/foxglove_client.py: the Foxglove WebSocket protocol over ``websockets``) runs
in this process and reads every message, without decoding it: a browser on the same machine
would cost the cell more, but that is the browser's cost, not the view's.

    python benchmarks/bench_viewer.py [--pairs 3] [--sim-time 3] [--domain 82] [--set NAME=VALUE ...]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))  # the protocol client of the tests
from foxglove_client import ViewClient, free_port  # noqa: E402

from arms_cell.interfaces import topics  # noqa: E402

#: The channels the client waits for before it subscribes to every channel advertised.
AWAITED = [topics.TF.name, topics.TF_STATIC.name, topics.CUTTING_JOINTS.name, topics.MEAT_MARKERS.name]


def watch(port: int, counted: dict[str, int]) -> None:
    """The client: connect, subscribe to every channel once the main ones are advertised, read
    every message until the server closes the connection."""
    client = ViewClient(f"ws://127.0.0.1:{port}", timeout=120)
    client.await_channels(AWAITED, 120)
    client.subscribe(sorted(client.channels))
    while not client.closed:
        message = client.receive(5.0)
        if message is not None:
            counted["messages"] += 1
            counted["bytes"] += len(message.payload)


def run(out: Path, assignments: list[str], domain: int, view: bool) -> dict:
    """One cell; its summary, and what the client read (with the view)."""
    sets = [arg for assignment in assignments for arg in ("--set", assignment)]
    port = free_port()
    command = ["cell", "--experiment", "2", "--out", str(out), "--overwrite", *sets, "--domain", str(domain)]
    counted = {"messages": 0, "bytes": 0}
    cell = subprocess.Popen([*command, *(["--view", "--view-port", str(port)] if view else [])],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    client = threading.Thread(target=watch, args=(port, counted), daemon=True) if view else None
    if client is not None:
        client.start()
    _, stderr = cell.communicate()
    if client is not None:
        client.join(timeout=30)
    summary = json.loads((out / "summary.json").read_text())
    if not summary.get("stepping_real_time_factor"):
        raise RuntimeError(f"the cell in {out} gave no real-time factor (exit {cell.returncode}): {stderr[-2000:]}")
    return {**summary, "client": counted}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=3, help="runs without and with the view, interleaved")
    parser.add_argument("--sim-time", type=float, default=3.0, help="simulated seconds per run")
    parser.add_argument("--domain", type=int, default=82)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter for every run")
    args = parser.parse_args()
    assignments = [f"run.max_sim_time={args.sim_time}", *args.set]
    print(f"== {args.pairs} pairs of {args.sim_time:g} s of experiment 2 ({', '.join(assignments)}); load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    rtf: dict[bool, list[float]] = {False: [], True: []}
    with tempfile.TemporaryDirectory() as tmp:
        for pair in range(args.pairs):
            for view in ((False, True) if pair % 2 == 0 else (True, False)):
                start = time.monotonic()
                summary = run(Path(tmp) / "run", assignments, args.domain, view)
                rtf[view].append(summary["stepping_real_time_factor"])
                client = summary["client"]
                seen = (f"; the client read {client['messages']} messages, {client['bytes'] / 1e6:.1f} MB"
                        if view else "")
                print(f"  pair {pair + 1} {'with the view   ' if view else 'without the view'}: "
                      f"x{summary['stepping_real_time_factor']:.3f} real time while stepping, "
                      f"x{summary['real_time_factor']:.3f} over the run ({time.monotonic() - start:.0f} s){seen}",
                      flush=True)
    without, with_view = statistics.median(rtf[False]), statistics.median(rtf[True])
    print(f"  medians: without x{without:.3f}, with x{with_view:.3f}; with / without {with_view / without:.3f}; "
          f"spread of the runs without (max / min) {max(rtf[False]) / min(rtf[False]):.3f}")


if __name__ == "__main__":
    main()
