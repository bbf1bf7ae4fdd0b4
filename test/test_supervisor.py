"""The passage state machine's transitions, on a synthetic guide line and link count."""

from __future__ import annotations

import numpy as np
import pytest

from arms_cell.config import CellParams, load_cell_params
from arms_cell.config.supervisor import SupervisorParams
from arms_cell.control.trajectory import R_INIT
from arms_cell.supervisor.passages import PassageRecord, Phase, Supervisor

DT = 1e-3
KNIFE = np.array([0.22, 0.19, 0.38])
LINE = np.column_stack([np.linspace(0.25, 0.55, 31), 0.2 + (np.linspace(0.25, 0.55, 31) - 0.4) ** 2, np.full(31, 0.35)])


def make(**overrides) -> Supervisor:
    return Supervisor(SupervisorParams(**overrides), KNIFE, R_INIT)


def run(supervisor: Supervisor, links_per_passage: list[int], t_max: float = 120.0) -> list[tuple[float, Phase]]:
    """Step the supervisor; each cut removes the next count of links as it starts."""
    intact = sum(links_per_passage)
    transitions, phase, t = [], supervisor.phase, 0.0
    while t < t_max and not supervisor.finished:
        new = supervisor.update(t, supervisor.target(t).position, intact, LINE, t)
        if new is not phase:
            transitions.append((t, new))
            if new is Phase.CUT:
                intact -= links_per_passage[supervisor.passage_index - 1]
            phase = new
        t += DT
    return transitions


def test_waits_for_the_pull_then_acquires() -> None:
    supervisor = make(start_delay=0.5)
    assert supervisor.update(0.2, KNIFE, 10, LINE, 0.2) is Phase.WAIT
    assert supervisor.update(0.5, KNIFE, 10, LINE, 0.1) is Phase.ACQUIRE
    # a line taken before ACQUIRE began is stale
    assert supervisor.update(0.501, KNIFE, 10, LINE, 0.4) is Phase.ACQUIRE
    assert supervisor.update(0.502, KNIFE, 10, LINE, 0.502) is Phase.APPROACH
    record = supervisor.passages[0]
    assert record.index == 1 and record.depth == 0.35
    assert record.knife_height == pytest.approx(0.349)
    np.testing.assert_allclose(record.coeffs, [0.2 + 0.16, -0.8, 1.0], atol=1e-9)


def test_full_run_visits_the_phases_in_order_and_ends_done() -> None:
    supervisor = make()
    transitions = run(supervisor, [4, 3, 3, 2, 2])
    phases = [phase for _, phase in transitions]
    one_passage = [Phase.APPROACH, Phase.DESCEND, Phase.CUT, Phase.RETREAT, Phase.ACQUIRE]
    assert phases[0] is Phase.ACQUIRE
    assert phases[1:-1] == (one_passage * 5)[:-1]
    assert phases[-1] is Phase.DONE
    assert [p.depth for p in supervisor.passages] == [0.35, 0.33, 0.31, 0.29, 0.27]
    assert [p.links_before - p.links_after for p in supervisor.passages] == [4, 3, 3, 2, 2]
    # the last passage is floored above the table
    assert supervisor.passages[-1].knife_height == pytest.approx(0.2705)


def test_targets_are_continuous_across_phase_changes() -> None:
    supervisor = make()
    t, intact, previous = 0.0, 5, None
    while t < 30.0 and not supervisor.finished:
        phase = supervisor.update(t, supervisor.target(t).position, intact, LINE, t)
        target = supervisor.target(t)
        if previous is not None:
            assert np.linalg.norm(target.position - previous) < 0.2 * DT + 1e-9  # below 0.2 m/s
        previous = target.position
        if phase is Phase.RETREAT:
            intact = 0
        t += DT
    assert supervisor.phase is Phase.DONE


def test_cut_follows_the_fitted_line_at_the_knife_height() -> None:
    supervisor = make()
    t = 0.0
    while supervisor.phase is not Phase.CUT:
        supervisor.update(t, supervisor.target(t).position, 5, LINE, t)
        t += DT
    mid = supervisor.target(t + 0.5 * supervisor.planned.duration)
    assert mid.position[2] == pytest.approx(0.349)
    assert mid.position[1] == pytest.approx(0.2 + (mid.position[0] - 0.4) ** 2, abs=1e-9)


def test_no_guide_line_fails_with_a_reason() -> None:
    supervisor = make(acquire_timeout=0.2, start_delay=0.0)
    t = 0.0
    while not supervisor.finished and t < 2.0:
        supervisor.update(t, KNIFE, 5, None, -1.0)
        t += DT
    assert supervisor.phase is Phase.FAILED
    assert "no guide line" in supervisor.failure and "passage 1" in supervisor.failure


def test_links_left_after_the_last_passage_fails() -> None:
    supervisor = make(max_passages=2)
    run(supervisor, [1, 1, 5])
    assert supervisor.phase is Phase.FAILED
    assert "5 links still intact after 2 passages" in supervisor.failure


def test_a_short_line_is_refused() -> None:
    supervisor = make(start_delay=0.0)
    supervisor.update(0.0, KNIFE, 5, LINE[:2], 0.0)
    supervisor.update(0.001, KNIFE, 5, LINE[:2], 0.001)
    assert supervisor.phase is Phase.FAILED and "refused" in supervisor.failure


def test_the_pull_ends_when_the_last_link_is_cut() -> None:
    supervisor = make()
    t, intact, pulls = 0.0, 5, []
    while not supervisor.finished and t < 30.0:
        phase = supervisor.update(t, supervisor.target(t).position, intact, LINE, t)
        pulls.append((phase, intact, supervisor.pulling))
        if phase is Phase.CUT and t - supervisor.passages[-1].t_start > 0.5:
            intact = 0  # the last link is cut mid-passage
        t += DT
    assert all(pulling for _, links, pulling in pulls if links > 0)
    assert not any(pulling for _, links, pulling in pulls if links == 0)
    assert any(phase is Phase.CUT and not pulling for phase, _, pulling in pulls)  # before the retreat


def test_the_passage_is_fitted_again_to_the_latest_line_at_the_end_of_the_descent() -> None:
    """The valley moved 3 mm during the approach: the cut starts on the line seen then."""
    supervisor = make()
    moved = LINE + np.array([0.0, 0.003, 0.0])
    t = 0.0
    while supervisor.phase is not Phase.CUT:
        line = LINE if supervisor.phase in (Phase.WAIT, Phase.ACQUIRE) else moved
        supervisor.update(t, supervisor.target(t).position, 5, line, t)
        t += DT
    record = supervisor.passages[0]
    np.testing.assert_array_equal(record.guide_line, moved)
    assert record.line_stamp == pytest.approx(t - DT) and record.t_start == pytest.approx(t - DT)
    assert supervisor.target(t).position[1] == pytest.approx(supervisor.planned.planned_y_at(supervisor.target(t).position[0]))
    assert supervisor.planned.planned_y_at(0.4) == pytest.approx(0.203)


def test_the_curve_is_fitted_to_the_line_points_at_the_passage_level() -> None:
    """End points of the line on a lower level (a deformed end column whose bottom corner sticks
    out further in x) do not bend the fitted curve: only points within fit_level_band of the
    passage's depth enter (7); with fewer than 3 there, the whole line does."""
    supervisor = make(fit_level_band=0.005)
    x = np.linspace(0.25, 0.55, 30)
    line = np.column_stack([x, 0.2 + (x - 0.4) ** 2, np.full_like(x, 0.35)])
    line[[0, -1], 1] -= 0.008  # the lean's 8 mm at the table level
    line[[0, -1], 2] = 0.27
    assert np.allclose(supervisor.level_points(line, 1), line[1:-1])
    _, coeffs = supervisor.plan(line, 1)
    assert np.allclose(coeffs, [0.36, -0.8, 1.0], atol=1e-9)
    _, bent = supervisor.plan(line, 3)  # depth 0.31: no point near it, the whole line
    assert abs(bent[2] - 1.0) > 0.05
    assert np.array_equal(make(fit_level_band=0.0).level_points(line, 1), line)  # band 0: every point


def test_with_span_widest_a_passage_runs_over_the_widest_extent_of_the_lines_so_far() -> None:
    """The eye-in-hand camera loses the deep levels' ends under the leaning faces: a shorter
    line still gives a passage as long as the first, on its own curve (7)."""
    x = np.linspace(0.25, 0.55, 30)
    full = np.column_stack([x, 0.2 + (x - 0.4) ** 2, np.full_like(x, 0.33)])
    short = full[3:-5]
    for widest in (False, True):
        supervisor = make(fit_level_band=0.0)
        supervisor.span_widest = widest
        first, _ = supervisor.plan(full, 1)
        supervisor.passages.append(PassageRecord(index=1, depth=0.35, knife_height=first.depth,
                                                 coeffs=np.zeros(3), x_start=first.start[0], x_end=first.end[0],
                                                 guide_line=full, t_start=0.0))
        second, coeffs = supervisor.plan(short, 2)
        assert np.allclose(coeffs, [0.36, -0.8, 1.0], atol=1e-9)
        margin = supervisor.params.end_margin
        expected = (first.start[0], first.end[0]) if widest else (short[0, 0] - margin, short[-1, 0] + margin)
        assert np.allclose([second.start[0], second.end[0]], expected, atol=1e-12)
        assert second.start[1] == pytest.approx(0.2 + (second.start[0] - 0.4) ** 2, abs=1e-9)


def segments_of(supervisor: Supervisor, links_per_passage: list[int], t_max: float = 120.0) -> list:
    """Step the supervisor as :func:`run` does; every segment it started, in order, with the
    phase the supervisor entered next after it."""
    intact = sum(links_per_passage)
    segments, t = [supervisor.segment], 0.0
    while t < t_max and not supervisor.finished:
        phase = supervisor.phase
        new = supervisor.update(t, supervisor.target(t).position, intact, LINE, t)
        if new is Phase.CUT and phase is not Phase.CUT:
            intact -= links_per_passage[supervisor.passage_index - 1]
        if supervisor.segment is not segments[-1]:
            segments.append(supervisor.segment)
        t += DT
    return segments


def retreats(segments: list) -> list[list]:
    """The RETREAT segments after each passage's cut, one list per passage."""
    out = []
    for previous, segment in zip(segments, segments[1:]):
        if segment.phase is Phase.RETREAT:
            if previous.phase is Phase.CUT:
                out.append([])
            out[-1].append(segment)
    return out


def test_retreat_to_start_goes_up_then_back_above_the_passage_start_before_acquiring() -> None:
    supervisor = make()
    supervisor.retreat_to_start = True
    segments = segments_of(supervisor, [4, 3, 3])
    assert supervisor.phase is Phase.DONE
    phases = [s.phase for s in segments]
    one_passage = [Phase.APPROACH, Phase.DESCEND, Phase.CUT, Phase.RETREAT, Phase.RETREAT]
    # WAIT's hold, then per passage its five moves (ACQUIRE and DONE start none)
    assert phases == [Phase.WAIT] + one_passage * 3
    per_passage = retreats(segments)
    assert len(per_passage) == 3
    h, lift = supervisor.params.approach_height, supervisor.params.retreat_height
    for record, (cut, (up, back)) in zip(supervisor.passages,
                                         zip([s for s in segments if s.phase is Phase.CUT], per_passage)):
        end, start = cut.motion.end, cut.motion.start
        assert record.x_start == pytest.approx(start[0]) and record.x_end == pytest.approx(end[0])
        # up from the end of the cut to the first passage's curve (one line at every depth here: only z changes)
        np.testing.assert_allclose(up.motion.p0, end, atol=1e-9)
        np.testing.assert_allclose(up.motion.p1, [end[0], end[1], lift], atol=1e-12)
        # then across and up to the approach height, to above the passage's start
        np.testing.assert_allclose(back.motion.p0, up.motion.p1, atol=1e-9)
        np.testing.assert_allclose(back.motion.p1, [start[0], start[1], h], atol=1e-12)
        assert back.t0 == pytest.approx(up.t_end, abs=2 * DT)
        assert end[0] - start[0] > 0.3  # the move back is the passage's length (0.25..0.55 m + margins)
    # ACQUIRE follows the second retreat move only: the next APPROACH starts where it ended
    approaches = [s for s in segments if s.phase is Phase.APPROACH]
    for (_, back), approach in zip(per_passage, approaches[1:]):
        np.testing.assert_allclose(approach.motion.p0, back.motion.p1, atol=1e-9)
        assert approach.t0 >= back.t_end


def test_retreat_up_by_default_ends_above_the_passage_end_out_of_the_meat() -> None:
    """Up to the retreat height (straight up where every depth sees one line): above every passage
    depth, below the approach height (which the next approach rises to, above its own start)."""
    supervisor = make()
    assert supervisor.retreat_to_start is False
    segments = segments_of(supervisor, [4, 3, 3])
    assert supervisor.phase is Phase.DONE
    one_passage = [Phase.APPROACH, Phase.DESCEND, Phase.CUT, Phase.RETREAT]
    assert [s.phase for s in segments] == [Phase.WAIT] + one_passage * 3
    h = supervisor.params.retreat_height
    assert max(supervisor.params.depths) < h < supervisor.params.approach_height
    cuts = [s for s in segments if s.phase is Phase.CUT]
    per_passage = retreats(segments)
    assert [len(r) for r in per_passage] == [1, 1, 1]
    approaches = [s for s in segments if s.phase is Phase.APPROACH]
    for cut, (up,), approach in zip(cuts, per_passage, approaches[1:] + [None]):
        end = cut.motion.end
        np.testing.assert_allclose(up.motion.p1, [end[0], end[1], h], atol=1e-12)
        if approach is not None:  # the next passage's approach starts above the last one's end
            np.testing.assert_allclose(approach.motion.p0, up.motion.p1, atol=1e-9)
            assert approach.motion.p1[2] == supervisor.params.approach_height


@pytest.mark.parametrize(("clearance", "expected"), [(0.01, 0.36), (0.02, 0.37), (0.05, 0.38)])
def test_retreat_height_clears_the_shallowest_depth_up_to_the_approach_height(clearance: float,
                                                                              expected: float) -> None:
    params = load_cell_params(assignments=[f"supervisor.retreat_clearance={clearance}"]).supervisor
    assert params.retreat_height == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("retreat, source, expected", [
    ("auto", "camera", True), ("auto", "geometric", False),
    ("up", "camera", False), ("up", "geometric", False),
    ("to_start", "camera", True), ("to_start", "geometric", True),
])
def test_cell_params_retreat_to_start(retreat: str, source: str, expected: bool) -> None:
    params = load_cell_params(assignments=[f"supervisor.retreat={retreat}", f"vision.source={source}"])
    assert params.supervisor.retreat == retreat and params.vision.source == source
    assert params.retreat_to_start is expected


def test_cell_params_retreat_defaults_to_auto() -> None:
    assert CellParams().supervisor.retreat == "auto"
    assert CellParams().retreat_to_start is (CellParams().vision.source == "camera")


def test_a_deeper_passage_retreats_along_the_surfaces_lean_to_the_first_passages_curve() -> None:
    """The valley leans (its y grows by 1 mm per cm up, as the default surface does): each retreat
    rises from its cut's end to the first passage's curve at that x, not straight up through the
    face leaning over the knife."""
    supervisor = make()
    lean = 0.1  # dy/dz of the cutting surface

    def line_at(depth: float) -> np.ndarray:
        leaning = LINE.copy()
        leaning[:, 1] += lean * (depth - supervisor.depth_of(1))
        leaning[:, 2] = depth
        return leaning

    intact, t, segments = 10, 0.0, [supervisor.segment]
    while t < 120.0 and not supervisor.finished:
        phase = supervisor.phase
        line = line_at(supervisor.depth_of(max(supervisor.passage_index, 1) + (phase is Phase.ACQUIRE)))
        new = supervisor.update(t, supervisor.target(t).position, intact, line, t)
        if new is Phase.CUT and phase is not Phase.CUT:
            intact -= [4, 3, 3][supervisor.passage_index - 1]
        if supervisor.segment is not segments[-1]:
            segments.append(supervisor.segment)
        t += DT
    assert supervisor.phase is Phase.DONE and len(supervisor.passages) == 3
    first = supervisor.passages[0].coeffs
    for record, cut, (up,) in zip(supervisor.passages, [s for s in segments if s.phase is Phase.CUT],
                                  retreats(segments)):
        end = cut.motion.end
        y_top = float(np.polynomial.polynomial.polyval(end[0], first))
        np.testing.assert_allclose(up.motion.p1, [end[0], y_top, supervisor.params.retreat_height], atol=1e-12)
        # the cut's end is lower on the lean by the depth below the first passage
        assert y_top - end[1] == pytest.approx(lean * (supervisor.depth_of(1) - record.depth), abs=1e-9)
