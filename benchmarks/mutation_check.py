"""Mutation check of the timing core, the command gate and the two wire codecs: does the fast
tier catch a plausible mistake in them?

Each mutation below is a hand-written source edit (old snippet -> new snippet, each found
exactly once in the file) of arms_cell/cell/timing.py, arms_cell/cell/lockstep.py,
arms_cell/supervisor/segment_codec.py or arms_cell/interfaces/ground_truth.py. The committed
checkout (HEAD, or with --worktree the working tree as it is, without .git, .venv, build,
install) is copied once to a temporary folder; for each mutation the file is edited there, the
module's own fast-tier tests are run there (``pytest -q -x -m "not integration and not slow"``,
the copy first on sys.path and PYTHONPATH, no bytecode written), and the file restored. A
mutation is killed when a test fails (or its module no longer imports), survived when every
test passes.

    python benchmarks/mutation_check.py [--worktree] [--only SUBSTRING] [--list]

Run in a shell opened with `. ./env.sh`. The checkout is only read. Prints a Markdown table
(mutation, killed or survived, the first failing test). Exit status 0 when every mutation is
killed; 1 when any survived; 2 when a snippet is not found exactly once (the source changed:
update the list), the unmutated copy's tests fail, or pytest could not run them.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOT_COPIED = (".git", ".venv", "build", "install", "log", "out", "__pycache__", "*.pyc", ".pytest_cache")
FAST_TIER = "not integration and not slow"

TIMING = "arms_cell/cell/timing.py"
LOCKSTEP = "arms_cell/cell/lockstep.py"
SEGMENT_CODEC = "arms_cell/supervisor/segment_codec.py"
GROUND_TRUTH = "arms_cell/interfaces/ground_truth.py"

#: The fast-tier tests of each module (the quickest first: -x stops at the first failure).
TESTS = {
    TIMING: ("test/test_timing.py",),
    LOCKSTEP: ("test/test_timing.py",),
    SEGMENT_CODEC: ("test/test_codecs.py", "test/test_scene.py::test_segment_codec_round_trip_is_exact"),
    GROUND_TRUTH: ("test/test_codecs.py", "test/test_interfaces.py"),
}


@dataclass(frozen=True)
class Mutation:
    """A named edit of one file: each (old, new) pair replaces a snippet found exactly once."""

    path: str
    name: str
    edits: tuple[tuple[str, str], ...]

    def apply(self, source: str) -> str:
        for old, new in self.edits:
            if source.count(old) != 1:
                raise SnippetError(f"{self.path}: {self.name}: {old!r} found {source.count(old)} times, not once")
            source = source.replace(old, new)
        return source


class SnippetError(RuntimeError):
    """A mutation's snippet is not in its file exactly once (the source changed: update the list)."""


def mutation(path: str, name: str, old: str, new: str, *more: tuple[str, str]) -> Mutation:
    return Mutation(path, name, ((old, new), *more))


MUTATIONS = [
    # -- the camera schedule
    mutation(TIMING, "due: negative steps carry a frame", "return step == 0", "return step <= 0"),
    mutation(TIMING, "due: >= (every step a new frame)", "self.rate_hz) > frame_index((step - 1)",
             "self.rate_hz) >= frame_index((step - 1)"),
    mutation(TIMING, "due: compared with the next step", "frame_index((step - 1) * self.dt",
             "frame_index((step + 1) * self.dt"),
    mutation(TIMING, "last_usable: latency one step short", "j = step - self.latency_steps",
             "j = step - self.latency_steps + 1"),
    mutation(TIMING, "last_usable: latency one step long", "j = step - self.latency_steps",
             "j = step - self.latency_steps - 1"),
    mutation(TIMING, "last_usable: frame 0 never usable", "return j if j >= 0 else None", "return j if j > 0 else None"),
    mutation(TIMING, "last_usable: searches forward", "            j -= 1\n", "            j += 1\n"),
    mutation(TIMING, "camera_schedule: latency truncated, not rounded", "int(round(params.camera.latency / dt))",
             "int(params.camera.latency / dt)"),
    mutation(TIMING, "camera_schedule: latency in ms, not periods", "int(round(params.camera.latency / dt))",
             "int(round(params.camera.latency * 1000))"),
    # -- the step history
    mutation(TIMING, "StepHistory: evicts the newest", "popitem(last=False)", "popitem(last=True)"),
    mutation(TIMING, "StepHistory: keeps keep - 1", "while len(self._values) > self.keep",
             "while len(self._values) >= self.keep"),
    mutation(TIMING, "StepHistory: latest_step is the last added", "self.latest_step = max(self.latest_step, step)",
             "self.latest_step = step"),
    mutation(TIMING, "at_or_before: < (strictly before)", "            if s <= step:", "            if s < step:"),
    mutation(TIMING, "at_or_before: the oldest, not the latest", "for s in reversed(self._values):",
             "for s in self._values:"),
    # -- the guide-line inbox
    mutation(TIMING, "inbox keeps one line", "StepHistory(keep=256)", "StepHistory(keep=1)"),
    mutation(TIMING, "inbox add: no finiteness check", " and bool(np.all(np.isfinite(points)))", ""),
    mutation(TIMING, "inbox add: one finite value suffices", "np.all(np.isfinite(points))",
             "np.any(np.isfinite(points))"),
    mutation(TIMING, "inbox add: no ndim check", "points.ndim == 2 and ", ""),
    mutation(TIMING, "inbox add: rows checked, not columns", "points.shape[1] == 3", "points.shape[0] == 3"),
    mutation(TIMING, "inbox add: a malformed line kept", "self.lines.add(step, points if valid else None)",
             "self.lines.add(step, points)"),
    mutation(TIMING, "inbox add: always says well formed", "        return valid\n", "        return True\n"),
    mutation(TIMING, "ready_for: > (one frame late)", "self.lines.latest_step >= needed", "self.lines.latest_step > needed"),
    mutation(TIMING, "ready_for: waits before any frame", "return needed is None or self.lines",
             "return needed is not None and self.lines"),
    mutation(TIMING, "line_for: the latest frame, not the usable one", "self.lines.at_or_before(needed)",
             "self.lines.at_or_before(step)"),
    mutation(TIMING, "line_for: stamped when usable, not when taken", "return line, frame_step * self.schedule.dt",
             "return line, (frame_step + self.schedule.latency_steps) * self.schedule.dt"),
    mutation(TIMING, "line_for: stamp 0 before any frame", "return None, -np.inf", "return None, 0.0"),
    # -- the supervisor's delay
    mutation(TIMING, "SUPERVISOR_DELAY = 1", "SUPERVISOR_DELAY = 2", "SUPERVISOR_DELAY = 1"),
    mutation(TIMING, "SUPERVISOR_DELAY = 3", "SUPERVISOR_DELAY = 2", "SUPERVISOR_DELAY = 3"),
    mutation(TIMING, "used_at: one period newer than has_used_at", "source = step - SUPERVISOR_DELAY\n",
             "source = step - SUPERVISOR_DELAY + 1\n"),
    mutation(TIMING, "has_used_at: <= (no wait at k = delay)", "return step - SUPERVISOR_DELAY < 0 or",
             "return step - SUPERVISOR_DELAY <= 0 or"),
    mutation(TIMING, "used_at: the initial at k = delay", "self.initial if source < 0", "self.initial if source <= 0"),
    mutation(TIMING, "Decisions keep 2", "StepHistory(keep=16)", "StepHistory(keep=2)"),
    # -- the end of the run
    mutation(TIMING, "end_of_run: > (one step late)", "step >= int(round(params.run.max_sim_time",
             "step > int(round(params.run.max_sim_time"),
    mutation(TIMING, "end_of_run: max_sim_time truncated", "int(round(params.run.max_sim_time / params.dt))",
             "int(params.run.max_sim_time / params.dt)"),
    mutation(TIMING, "end_of_run: finished only counts at max_sim_time", "decision.finished or step",
             "decision.finished and step"),
    # -- the command gate
    # -- the command delay
    mutation(TIMING, "command_source: the answer to this state", "source = step - delay\n", "source = step\n"),
    mutation(TIMING, "command_source: a hold at step d", "return source if source >= 0 else None",
             "return source if source > 0 else None"),
    # -- the command gate
    mutation(LOCKSTEP, "offer: stale commands accepted", "if not first <= step <= state:", "if not step <= state:"),
    mutation(LOCKSTEP, "offer: early commands accepted", "if not first <= step <= state:", "if not first <= step:"),
    mutation(LOCKSTEP, "offer: the window a period short", "first = state - self.delay\n",
             "first = state - self.delay + 1\n"),
    mutation(LOCKSTEP, "offer: wrong length said non-finite", "Refusal(RefusalKind.WRONG_LENGTH, str(exc))",
             "Refusal(RefusalKind.NON_FINITE, str(exc))"),
    mutation(LOCKSTEP, "offer: non-finite said wrong length", "Refusal(RefusalKind.NON_FINITE, str(exc))",
             "Refusal(RefusalKind.WRONG_LENGTH, str(exc))"),
    mutation(LOCKSTEP, "offer: refusals not counted", "        self.rejected += 1\n", ""),
    mutation(LOCKSTEP, "offer: a refusal drops the command held", "        self.rejected += 1\n",
             "        self.held.get(step, {}).pop(arm, None)\n        self.rejected += 1\n"),
    mutation(LOCKSTEP, "offer: not validated", "self.guards[arm].validate(np.array(effort, dtype=float))",
             "np.array(effort, dtype=float)"),
    mutation(LOCKSTEP, "offer: clamped at the gate", "self.guards[arm].validate(np.array(effort, dtype=float))",
             "self.guards[arm].check(np.array(effort, dtype=float))"),
    mutation(LOCKSTEP, "missing: the arms that answered", "if arm not in held]", "if arm in held]"),
    mutation(LOCKSTEP, "missing: the answers to this state", "held = self.held.get(source, {})",
             "held = self.held.get(state, {})"),
    mutation(LOCKSTEP, "take: the commands stay held", "return self.held.pop(source, {})",
             "return dict(self.held.get(source, {}))"),
    mutation(LOCKSTEP, "take: the newer answers dropped", "return self.held.pop(source, {})",
             "taken = self.held.pop(source, {}); self.held = {}; return taken"),
    mutation(LOCKSTEP, "RateLimitedLog: <= (refused at one period)", "< self.period:", "<= self.period:"),
    mutation(LOCKSTEP, "RateLimitedLog: a refused message restarts the period",
             "        if now - self._last.get(kind, -math.inf) < self.period:\n            return False\n"
             "        self._last[kind] = now\n",
             "        last, self._last[kind] = self._last.get(kind, -math.inf), now\n"
             "        if now - last < self.period:\n            return False\n"),
    mutation(LOCKSTEP, "RateLimitedLog: the first waits a period after t = 0", "self._last.get(kind, -math.inf)",
             "self._last.get(kind, 0.0)"),
    mutation(LOCKSTEP, "RateLimitedLog: kinds share one clock", "self._last.get(kind, -math.inf)",
             'self._last.get("", -math.inf)', ("self._last[kind] = now", 'self._last[""] = now')),
    # -- the supervisor's decision vector
    mutation(SEGMENT_CODEC, "decode: 7 numbers accepted", "values.size < 8", "values.size < 7"),
    mutation(SEGMENT_CODEC, "decode: NaN accepted", " or not np.all(np.isfinite(values))", ""),
    mutation(SEGMENT_CODEC, "decode: phase code past the last accepted", "0 <= phase_code < len(PHASES)",
             "0 <= phase_code <= len(PHASES)"),
    mutation(SEGMENT_CODEC, "decode: negative phase code accepted", "0 <= phase_code < len(PHASES)",
             "phase_code < len(PHASES)"),
    mutation(SEGMENT_CODEC, "decode: passage and depth columns swapped", "phase, int(values[2]), float(values[3]),",
             "phase, int(values[3]), float(values[2]),"),
    mutation(SEGMENT_CODEC, "encode: passage and depth columns swapped", "float(passage), float(depth)",
             "float(depth), float(passage)"),
    mutation(SEGMENT_CODEC, "decode: t0 and duration swapped", "t0, duration = values[6], values[7]",
             "t0, duration = values[7], values[6]"),
    mutation(SEGMENT_CODEC, "decode: x_start and x_end swapped", "values[8:11], values[11], values[12],",
             "values[8:11], values[12], values[11],"),
    mutation(SEGMENT_CODEC, "decode: R0 and R1 swapped", "values[14:23].reshape(3, 3),", "values[23:32].reshape(3, 3),",
             ("values[23:32].reshape(3, 3), duration", "values[14:23].reshape(3, 3), duration")),
    mutation(SEGMENT_CODEC, "encode: R0 column-major", "*motion.r0.reshape(-1)", "*motion.r0.T.reshape(-1)"),
    mutation(SEGMENT_CODEC, "decode: pulling always on", "bool(values[4]))", "True)"),
    mutation(SEGMENT_CODEC, "decode: a move's length unchecked", "kind == MOVE and values.size == 32",
             "kind == MOVE and values.size >= 32"),
    mutation(SEGMENT_CODEC, "TickDecoder: the step not moved", "self._tick = replace(self._tick, step=int(values[0]))",
             "pass"),
    mutation(SEGMENT_CODEC, "TickDecoder: a change of the head alone missed", "values[1:] != self._body",
             "values[5:] != self._body[4:]"),
    mutation(SEGMENT_CODEC, "TickDecoder: a non-finite step not refused",
             "elif not values or not math.isfinite(values[0]):", "elif not values:"),
    mutation(SEGMENT_CODEC, "initial_tick at step 0", "encode(-1, Phase.WAIT", "encode(0, Phase.WAIT"),
    # -- the ground truth vector
    mutation(GROUND_TRUTH, "decode: one value short accepted", "if len(data) < WIDTH:", "if len(data) < WIDTH - 1:"),
    mutation(GROUND_TRUTH, "decode: integers kept as floats", 'elif f.type == "int":', 'elif f.type == "integer":'),
    mutation(GROUND_TRUTH, "columns: positions two wide", "            index += 3\n", "            index += 2\n"),
    mutation(GROUND_TRUTH, "encode: positions reversed", "data.extend(float(v) for v in value)",
             "data.extend(float(v) for v in reversed(value))"),
    mutation(GROUND_TRUTH, "decode: positions reversed", "tuple(float(v) for v in data[column])",
             "tuple(float(v) for v in data[column][::-1])"),
    mutation(GROUND_TRUTH, "WIDTH one too many", "else c + 1 for c in COLUMNS.values())",
             "else c + 2 for c in COLUMNS.values())"),
    mutation(GROUND_TRUTH, "guide_error_or_none: always None",
             "None if math.isnan(self.guide_error) else self.guide_error", "None"),
    mutation(GROUND_TRUTH, "guide_error_or_none: NaN given as is",
             "None if math.isnan(self.guide_error) else self.guide_error", "self.guide_error"),
    mutation(GROUND_TRUTH, "face_clearance_or_none: always None",
             "None if math.isnan(self.face_clearance) else self.face_clearance", "None"),
]


@dataclass(frozen=True)
class Outcome:
    killed: bool
    by: str  # the first failing test (or the error), "" when survived
    seconds: float


def run_tests(copy: Path, tests: tuple[str, ...], env: dict[str, str]) -> tuple[int, str]:
    """pytest's exit code on ``tests`` in the copy, and the first failing test or error line."""
    command = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-rfE", "-m", FAST_TIER, *tests]
    done = subprocess.run(command, cwd=copy, env=env, capture_output=True, text=True)
    failed = re.findall(r"^(?:FAILED|ERROR) (.+?)(?: - |$)", done.stdout, flags=re.MULTILINE)
    return done.returncode, failed[0] if failed else "".join(done.stdout.strip().splitlines()[-1:])


def snapshot(copy: Path, worktree: bool) -> None:
    """The checkout at ``copy``: HEAD's files (git archive), or the working tree's."""
    if worktree:
        shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(*NOT_COPIED), symlinks=True)
        return
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "HEAD"],
                             capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(copy, filter="data")


def check(mutations: list[Mutation], worktree: bool, list_only: bool) -> int:
    with tempfile.TemporaryDirectory(prefix="arms_cell_mutants_") as folder:
        copy = Path(folder) / "checkout"
        snapshot(copy, worktree)
        sources = {m.path: (copy / m.path).read_text() for m in mutations}
        mutants = {m: m.apply(sources[m.path]) for m in mutations}  # every snippet is checked before any run
        if list_only:
            print("\n".join(f"{m.path}: {m.name}" for m in mutations))
            return 0
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1",
               "PYTHONPATH": os.pathsep.join([str(copy), *filter(None, [os.environ.get("PYTHONPATH")])])}
        where = subprocess.run([sys.executable, "-c", "import arms_cell; print(arms_cell.__file__)"],
                               cwd=copy, env=env, capture_output=True, text=True).stdout.strip()
        if not Path(where).is_relative_to(copy):
            print(f"the copy's arms_cell is not the one imported ({where!r}): nothing checked", file=sys.stderr)
            return 2
        for tests in sorted({TESTS[m.path] for m in mutations}):
            code, line = run_tests(copy, tests, env)
            if code != 0:
                print(f"the unmutated copy fails {' '.join(tests)} (pytest exit {code}: {line}): nothing checked",
                      file=sys.stderr)
                return 2
        outcomes: dict[Mutation, Outcome] = {}
        for i, m in enumerate(mutations, 1):
            target = copy / m.path
            target.write_text(mutants[m])
            start = time.monotonic()
            try:
                code, line = run_tests(copy, TESTS[m.path], env)
            finally:
                target.write_text(sources[m.path])
            if code not in (0, 1, 2):  # 2: collection error (the mutant does not import); else pytest failed
                print(f"pytest could not run {m.name!r} (exit {code}: {line})", file=sys.stderr)
                return 2
            outcomes[m] = Outcome(code != 0, line if code != 0 else "", time.monotonic() - start)
            print(f"[{i}/{len(mutations)}] {'killed  ' if code else 'SURVIVED'} {m.name}", file=sys.stderr, flush=True)
    print_table(outcomes)
    return 1 if any(not o.killed for o in outcomes.values()) else 0


def print_table(outcomes: dict[Mutation, Outcome]) -> None:
    print("| # | file | mutation | result | killed by |")
    print("|---|---|---|---|---|")
    for i, (m, o) in enumerate(outcomes.items(), 1):
        print(f"| {i} | {Path(m.path).name} | {m.name} | {'killed' if o.killed else '**survived**'} | {o.by} |")
    survived = sum(not o.killed for o in outcomes.values())
    print(f"\n{len(outcomes) - survived} of {len(outcomes)} mutations killed, {survived} survived "
          f"({sum(o.seconds for o in outcomes.values()):.0f} s of tests)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worktree", action="store_true", help="the working tree as it is, not HEAD")
    parser.add_argument("--only", default="", help="only the mutations whose name contains this")
    parser.add_argument("--list", action="store_true", help="list the mutations and check their snippets; run nothing")
    args = parser.parse_args()
    try:
        sys.exit(check([m for m in MUTATIONS if args.only in m.name], args.worktree, args.list))
    except SnippetError as exc:
        print(exc, file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
