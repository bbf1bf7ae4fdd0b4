"""Our own two messages, the supervisor's decision and the sim's ground truth: their flat forms
at their documented indices, exact both ways and refused when malformed; and their messages
(arms_cell_interfaces), exact both ways, with the constants the package's codes use, decoded by
name by an independent reader (rosbags) from the installed definitions."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from arms_cell_interfaces.msg import KnifeMotion, SupervisorDecision
from rclpy.serialization import deserialize_message, serialize_message

from arms_cell.control.motion import LinearMove
from arms_cell.control.trajectory import R_INIT, PassageTrajectory
from arms_cell.interfaces.ground_truth import COLUMNS, WIDTH, GroundTruth
from arms_cell.interfaces.stamps import ns_of_step
from arms_cell.nodes import convert
from arms_cell.supervisor.passages import Phase, Segment
from arms_cell.supervisor.segment_codec import (
    MOVE,
    PASSAGE,
    PHASES,
    SegmentDecodeError,
    TickDecoder,
    decode,
    encode,
    initial_tick,
    values_of_message,
)
from own_types import typestore

DT = 1e-3  # s, the control period


def rotation(axis: list[float], angle: float) -> np.ndarray:
    """Rodrigues: R = I + sin(θ) [u]x + (1 - cos θ) [u]x², u = axis / |axis|, θ in rad."""
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    cross = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross


#: Two different rotations, neither symmetric (a transposed one does not read the same).
R0, R1 = rotation([1.0, 2.0, 3.0], 0.7) @ R_INIT, rotation([-2.0, 1.0, 0.5], 1.9)
MOVE_SEGMENT = Segment(Phase.APPROACH, 1.25, LinearMove(np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.5, 0.6]),
                                                        R0, R1, 2.5), passage=3)
PASSAGE_SEGMENT = Segment(Phase.CUT, 4.5, PassageTrajectory([0.2, 0.05, -0.3], 0.25, 0.55, 0.34, 6.0), passage=2)


# -- the supervisor's decision ----------------------------------------------------------------

def test_a_move_lies_at_its_documented_indices() -> None:
    vector = encode(17, Phase.APPROACH, 3, 0.345, MOVE_SEGMENT, pulling=False)
    assert len(vector) == 32
    assert vector[:8] == [17.0, float(PHASES.index(Phase.APPROACH)), 3.0, 0.345, 0.0, float(MOVE), 1.25, 2.5]
    assert vector[8:14] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert vector[14:23] == [R0[0, 0], R0[0, 1], R0[0, 2], R0[1, 0], R0[1, 1], R0[1, 2], R0[2, 0], R0[2, 1], R0[2, 2]]
    assert vector[23:32] == R1.reshape(-1).tolist()  # row-major too


def test_a_passage_lies_at_its_documented_indices() -> None:
    vector = encode(9, Phase.CUT, 2, 0.34, PASSAGE_SEGMENT)
    assert len(vector) == 14
    assert vector[:8] == [9.0, float(PHASES.index(Phase.CUT)), 2.0, 0.34, 1.0, float(PASSAGE), 4.5, 6.0]
    assert vector[8:] == [0.2, 0.05, -0.3, 0.25, 0.55, 0.34]


@pytest.mark.parametrize("phase", list(Phase))
@pytest.mark.parametrize("segment", [MOVE_SEGMENT, PASSAGE_SEGMENT], ids=["move", "passage"])
def test_a_decision_round_trips_field_by_field(phase: Phase, segment: Segment) -> None:
    for pulling in (True, False):
        tick = decode(np.array(encode(123456, phase, 4, 0.3125, segment, pulling)))
        assert (tick.step, tick.phase, tick.passage, tick.depth, tick.pulling) == (123456, phase, 4, 0.3125, pulling)
        assert (tick.segment.phase, tick.segment.t0, tick.segment.passage) == (phase, segment.t0, 4)
        got, sent = tick.segment.motion, segment.motion
        assert type(got) is type(sent) and got.duration == sent.duration
        if isinstance(sent, LinearMove):
            for name in ("p0", "p1", "r0", "r1"):
                np.testing.assert_array_equal(getattr(got, name), getattr(sent, name), err_msg=name)
        else:
            np.testing.assert_array_equal(got.coeffs, sent.coeffs)
            np.testing.assert_array_equal(got.start, sent.start)
            np.testing.assert_array_equal(got.end, sent.end)
            assert got.depth == sent.depth
        for t in np.linspace(segment.t0 - 1.0, segment.t_end + 1.0, 23):
            a, b = segment.sample(t), tick.segment.sample(t)
            np.testing.assert_array_equal(a.position, b.position)
            np.testing.assert_array_equal(a.rotation, b.rotation)


def malformed_decisions() -> dict[str, list[float]]:
    move, passage = encode(5, Phase.APPROACH, 1, 0.3, MOVE_SEGMENT), encode(5, Phase.CUT, 1, 0.3, PASSAGE_SEGMENT)
    cases = {
        "empty": [], "seven numbers": move[:7],
        "phase code -1": [5.0, -1.0, *move[2:]], "phase code past the last": [5.0, float(len(PHASES)), *move[2:]],
        "motion kind 2": [*move[:5], 2.0, *move[6:]],
        "a move of 14 numbers": move[:14], "a move of 31": move[:31], "a move of 33": [*move, 0.0],
        "a passage of 13 numbers": passage[:13], "a passage of 32": [*passage, *[0.0] * 18],
        "a passage marked as a move": [*passage[:5], float(MOVE), *passage[6:]],
    }
    for index in (0, 3, 7, 13, 31):
        cases[f"NaN at {index}"] = move[:index] + [math.nan] + move[index + 1:]
    cases["inf at 12 of a passage"] = passage[:12] + [math.inf] + passage[13:]
    return cases


MALFORMED_DECISIONS = malformed_decisions()


@pytest.mark.parametrize("name", MALFORMED_DECISIONS)
def test_a_malformed_decision_is_refused(name: str) -> None:
    with pytest.raises(SegmentDecodeError):
        decode(MALFORMED_DECISIONS[name])


def test_a_decision_as_a_matrix_is_refused() -> None:
    with pytest.raises(SegmentDecodeError):
        decode(np.array([encode(5, Phase.CUT, 1, 0.3, PASSAGE_SEGMENT)] * 2))


def test_the_tick_decoder_rebuilds_the_motion_only_when_the_decision_changes() -> None:
    decoder = TickDecoder()
    vector = encode(10, Phase.CUT, 2, 0.34, PASSAGE_SEGMENT)
    first = decoder(vector)
    again = decoder([11.0, *vector[1:]])  # the same decision, answering the next state
    assert again.step == 11 and first.step == 10
    assert again.segment is first.segment and again.phase is Phase.CUT
    changed = decoder(encode(12, Phase.RETREAT, 2, 0.34, MOVE_SEGMENT, pulling=False))
    assert (changed.step, changed.phase, changed.pulling) == (12, Phase.RETREAT, False)
    assert isinstance(changed.segment.motion, LinearMove)
    assert decoder(encode(13, Phase.RETREAT, 2, 0.34, MOVE_SEGMENT, pulling=True)).pulling is True  # one field moved
    with pytest.raises(SegmentDecodeError):
        decoder([math.nan, *encode(14, Phase.RETREAT, 2, 0.34, MOVE_SEGMENT)[1:]])  # the same body, no step


def test_the_initial_decision_holds_the_knife_before_step_zero() -> None:
    position = np.array([0.22, 0.19, 0.38])
    tick = initial_tick(position, R_INIT)
    assert (tick.step, tick.phase, tick.passage, tick.depth, tick.pulling) == (-1, Phase.WAIT, 0, 0.0, True)
    assert not tick.finished and tick.viewing_depth is None
    for t in (0.0, 0.5, 100.0):
        np.testing.assert_array_equal(tick.segment.sample(t).position, position)
        np.testing.assert_array_equal(tick.segment.sample(t).rotation, R_INIT)


# -- the ground truth -------------------------------------------------------------------------

#: Layout v1: the columns every reader of /sim/ground_truth (and of the bags) relies on.
GROUND_TRUTH_V1 = {
    "step": 0, "guide_error": 1, "links_intact": 2, "pulling_speed": 3, "damage_events": 4, "links_cut": 5,
    "links_broken": 6, "torque_clamps_cutting": 7, "torque_clamps_pulling": 8, "damage_max_depth": 9,
    "knife_position": slice(10, 13), "pulling_position": slice(13, 16), "limit_crossings_cutting": 16,
    "limit_crossings_pulling": 17, "face_clearance": 18,
}


def test_the_ground_truth_columns_are_those_of_layout_v1() -> None:
    assert COLUMNS == GROUND_TRUTH_V1 and WIDTH == 19


def truth(guide_error: float, face_clearance: float) -> GroundTruth:
    return GroundTruth(
        step=987654, guide_error=guide_error, links_intact=41, pulling_speed=0.0125, damage_events=2, links_cut=37,
        links_broken=1, torque_clamps_cutting=5, torque_clamps_pulling=6, damage_max_depth=0.0031,
        knife_position=(0.31, -0.02, 0.355), pulling_position=(0.12, 0.44, 0.39), limit_crossings_cutting=3,
        limit_crossings_pulling=4, face_clearance=face_clearance)


@pytest.mark.parametrize(("guide_error", "face_clearance"), [(-0.0021, 0.004), (0.0, math.nan), (math.nan, 0.0)])
def test_the_ground_truth_round_trips_with_its_types(guide_error: float, face_clearance: float) -> None:
    sent = truth(guide_error, face_clearance)
    vector = sent.encode()
    assert len(vector) == WIDTH and all(type(v) is float for v in vector)
    got = GroundTruth.decode(np.array([*vector, 7.0, 8.0]))  # a later layout's extra columns are ignored
    for field in dataclasses.fields(GroundTruth):
        a, b = getattr(sent, field.name), getattr(got, field.name)
        assert type(a) is type(b), field.name
        if isinstance(a, tuple):
            assert all(type(v) is float for v in b), field.name
        np.testing.assert_equal(b, a, err_msg=field.name)  # NaN equals NaN here
    assert GroundTruth.decode(vector).links_cut == 37  # exactly WIDTH values suffice


@pytest.mark.parametrize("value", [0.0, -0.0021, 0.004])
def test_off_the_object_the_guide_error_and_clearance_are_none(value: float) -> None:
    assert truth(value, math.nan).guide_error_or_none == value
    assert truth(value, math.nan).face_clearance_or_none is None
    assert truth(math.nan, value).guide_error_or_none is None
    assert truth(math.nan, value).face_clearance_or_none == value


def test_a_ground_truth_one_value_short_is_refused() -> None:
    with pytest.raises(ValueError, match=f"has {WIDTH - 1} values, {WIDTH} needed"):
        GroundTruth.decode(truth(0.0, 0.0).encode()[:-1])


# -- on the wire: arms_cell_interfaces ---------------------------------------------------------

def test_the_messages_constants_are_the_codes_the_package_uses() -> None:
    assert [getattr(SupervisorDecision, f"PHASE_{phase.name}") for phase in PHASES] == list(range(len(PHASES)))
    assert (KnifeMotion.KIND_MOVE, KnifeMotion.KIND_PASSAGE) == (MOVE, PASSAGE)


@pytest.mark.parametrize("phase", list(Phase))
@pytest.mark.parametrize("segment", [MOVE_SEGMENT, PASSAGE_SEGMENT], ids=["move", "passage"])
def test_a_decision_message_carries_the_vector_exactly(phase: Phase, segment: Segment) -> None:
    """Through the message and its CDR bytes, the decision comes back to the same float64s (the
    graph must plan what the in-process runner plans); the step travels as the header's stamp."""
    for pulling in (True, False):
        vector = encode(123456, phase, 4, 0.3125, segment, pulling)
        stamp = convert.stamp_of_step(123456, DT)
        msg = convert.supervisor_decision(stamp, decode(vector))
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (123, 456_000_000, "world")
        wire = deserialize_message(serialize_message(msg), SupervisorDecision)
        assert values_of_message(wire, DT) == vector


def test_a_decision_message_of_an_unknown_motion_kind_is_refused() -> None:
    msg = convert.supervisor_decision(convert.stamp_of_step(3, DT), decode(encode(3, Phase.CUT, 1, 0.3, PASSAGE_SEGMENT)))
    msg.motion.kind = 7
    with pytest.raises(SegmentDecodeError, match="motion kind 7.0"):
        decode(values_of_message(msg, DT))


@pytest.mark.parametrize(("guide_error", "face_clearance"), [(-0.0021, 0.004), (math.nan, math.nan)])
def test_a_ground_truth_message_round_trips(guide_error: float, face_clearance: float) -> None:
    sent = truth(guide_error, face_clearance)
    msg = convert.ground_truth(convert.stamp_of_step(sent.step, DT), sent)
    got = GroundTruth.of_message(deserialize_message(serialize_message(msg), type(msg)), DT)
    for field in dataclasses.fields(GroundTruth):
        np.testing.assert_equal(getattr(got, field.name), getattr(sent, field.name), err_msg=field.name)


def test_an_independent_reader_decodes_both_messages_by_name() -> None:
    """rosbags, from the .msg files `make setup` installs (what a bag's schema carries), reads
    the fields by their names and units."""
    store = typestore()
    tick = decode(encode(2500, Phase.CUT, 2, 0.34, PASSAGE_SEGMENT))
    decision = store.deserialize_cdr(serialize_message(convert.supervisor_decision(convert.stamp_of_step(2500, DT), tick)),
                                     "arms_cell_interfaces/msg/SupervisorDecision")
    assert (decision.header.stamp.sec, decision.header.stamp.nanosec) == (2, 500_000_000)
    assert (decision.phase, decision.passage, decision.depth) == (SupervisorDecision.PHASE_CUT, 2, 0.34)
    assert decision.motion.kind == KnifeMotion.KIND_PASSAGE
    assert decision.motion.line_coefficients.tolist() == [0.2, 0.05, -0.3]
    assert (decision.motion.x_start, decision.motion.x_end, decision.motion.knife_height) == (0.25, 0.55, 0.34)
    sent = truth(-0.0021, 0.004)
    got = store.deserialize_cdr(serialize_message(convert.ground_truth(convert.stamp_of_step(sent.step, DT), sent)),
                                "arms_cell_interfaces/msg/GroundTruth")
    assert got.header.stamp.sec * 10**9 + got.header.stamp.nanosec == ns_of_step(sent.step, DT)
    assert (got.links_cut, got.guide_error, got.knife_position.z) == (37, -0.0021, 0.355)
