"""How long a cell outlives its launcher: `cell` is killed (SIGKILL) mid-run, and the time until
no process of the cell is left is measured (the sim brakes and holds the arms, the recorder
closes the bag, the others end: arms_cell.nodes.lifeline), with what the sim and the recorder
said.

    python benchmarks/bench_orphaned_cell.py [--repeats 3] [--domain 38]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import tempfile
import time
from pathlib import Path

#: What the supervisor logs once the knife moves (the run is under way).
UNDER_WAY = "approach, passage 1"


def cell_processes(out: Path) -> list[str]:
    found = subprocess.run(["pgrep", "-f", str(out)], capture_output=True, text=True).stdout
    return found.split()


def one_run(out: Path, domain: int) -> float:
    """Seconds from the launcher's SIGKILL to the end of the cell's last process."""
    launcher = subprocess.Popen(["cell", "--out", str(out), "--domain", str(domain)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = out / "logs" / "supervisor.log"
    deadline = time.monotonic() + 180
    while not (log.exists() and UNDER_WAY in log.read_text(errors="replace")):
        if time.monotonic() > deadline:
            launcher.kill()
            raise SystemExit(f"the run did not get under way within 180 s (see {out / 'logs'})")
        time.sleep(0.05)
    launcher.send_signal(signal.SIGKILL)
    killed = time.monotonic()
    launcher.wait()
    while cell_processes(out):
        time.sleep(0.02)
    return time.monotonic() - killed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--domain", type=int, default=38)
    args = parser.parse_args()
    seconds = []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as folder:
            seconds.append(one_run(Path(folder) / "run", args.domain))
            sim_log = (Path(folder) / "run" / "logs" / "sim.log").read_text(errors="replace")
            held = [line.split("]: ", 1)[-1] for line in sim_log.splitlines() if "arms held" in line]
            print(f"  {seconds[-1]:.2f} s  {held[0] if held else 'the sim said no hold'}")
    print(f"the launcher killed: no process of the cell left after {min(seconds):.2f}–{max(seconds):.2f} s "
          f"({args.repeats} runs)")


if __name__ == "__main__":
    main()
