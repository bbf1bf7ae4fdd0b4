"""The cutting model (conditions (3)–(6), swept test) and the muscle-damage detector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arms_cell.sim.cutting import (
    MuscleDamageDetector,
    depth_beyond_face,
    links_cut_along,
    links_cut_at,
)
from arms_cell.sim.lattice_tissue import LatticeTissue

D = 0.01  # m, tolerance d
# link 0: a diagonal in xy at z = 1; link 1: straight across the valley (x1 = x2), like the tissue's
A1 = np.array([[0.0, 0.0, 1.0], [0.5, 0.2, 1.0]])
A2 = np.array([[1.0, 1.0, 1.2], [0.5, 0.3, 0.9]])


def cut(tip) -> np.ndarray:
    return links_cut_at(np.array(tip, dtype=float), A1, A2, D)


@pytest.mark.parametrize(
    "tip, expected",
    [
        ([0.5, 0.5, 0.8], [True, False]),  # on the diagonal, below it
        ([0.5, 0.5, 1.05], [False, False]),  # (3): above the lower node of the diagonal
        ([0.5, 0.5, 1.0], [True, False]),  # (3) boundary: z_c = min(z1, z2) counts
        ([1.5, 1.5, 0.8], [False, False]),  # on the line but outside the box (4)(5)
        ([1.005, 1.005, 0.8], [True, False]),  # past the end, within the box grown by d
        ([0.5, 0.5 + 0.9 * D * math.sqrt(2), 0.8], [True, False]),  # 0.9 d from the line
        ([0.5, 0.5 + 1.1 * D * math.sqrt(2), 0.8], [False, False]),  # 1.1 d from the line
        ([0.5 + 0.5 * D, 0.25, 0.8], [False, True]),  # across-link: |x_c − x1| < d
        ([0.5 + 1.5 * D, 0.25, 0.8], [False, False]),  # |x_c − x1| > d
        ([0.5, 0.25, 0.95], [False, False]),  # above the across-link's lower node (z = 0.9)
        ([0.5, 0.3 + 0.5 * D, 0.8], [False, True]),  # beyond its end in y, within d
        ([0.5, 0.3 + 1.5 * D, 0.8], [False, False]),
    ],
)
def test_conditions_3_to_6(tip, expected) -> None:
    assert cut(tip).tolist() == expected


def test_tolerance_is_a_distance_in_metres_whatever_the_link_length() -> None:
    for scale in (0.01, 1.0, 100.0):
        a1, a2 = np.array([[0.0, 0.0, 1.0]]), np.array([[scale, 0.0, 1.0]])
        assert links_cut_at([0.5 * scale, 0.9 * D, 0.0], a1, a2, D)[0]
        assert not links_cut_at([0.5 * scale, 1.1 * D, 0.0], a1, a2, D)[0]


def test_a_link_that_is_a_point_in_xy_is_cut_within_its_box() -> None:
    a1, a2 = np.array([[0.2, 0.2, 1.0]]), np.array([[0.2, 0.2, 1.1]])
    assert links_cut_at([0.2 + 0.5 * D, 0.2, 0.9], a1, a2, D)[0]
    assert not links_cut_at([0.2 + 1.5 * D, 0.2, 0.9], a1, a2, D)[0]


def test_vectorised_over_tips_and_links() -> None:
    tips = np.array([[0.5, 0.5, 0.8], [0.5, 0.25, 0.8], [5.0, 5.0, 0.0]])
    assert links_cut_at(tips, A1, A2, D).tolist() == [[True, False], [False, True], [False, False]]


def test_swept_test_catches_a_knife_jumping_over_a_link() -> None:
    start, end = [0.45, 0.25, 0.8], [0.55, 0.25, 0.8]  # 10 cm in one step, across link 1
    assert not cut(start)[1] and not cut(end)[1]
    assert links_cut_along(start, end, A1, A2, D).tolist() == [False, True]
    assert not links_cut_along([0.45, 0.25, 0.95], [0.55, 0.25, 0.95], A1, A2, D).any()  # above it
    assert not links_cut_along([0.45, 0.45, 0.8], [0.55, 0.45, 0.8], A1, A2, D)[1]  # beside it


def test_swept_test_follows_the_knife_down() -> None:
    """Going down while crossing: cut only if the tip is below the link where it crosses it."""
    assert links_cut_along([0.40, 0.25, 1.0], [0.60, 0.25, 0.80], A1, A2, D)[1]  # z = 0.9 at x = 0.5
    assert not links_cut_along([0.40, 0.25, 1.1], [0.60, 0.25, 0.85], A1, A2, D)[1]  # z = 0.975 there


def test_depth_beyond_a_face() -> None:
    """Face of a muscle A (lying at y < face) leaning as y = 0.2 + 0.1 z over x, z ∈ [0, 1]."""
    x, z = np.meshgrid(np.linspace(0.0, 1.0, 5), np.linspace(0.0, 1.0, 4), indexing="ij")
    face = np.stack([x, 0.2 + 0.1 * z, z], axis=-1)
    assert depth_beyond_face([0.3, 0.24, 0.5], face, -1) == pytest.approx(0.01)
    assert depth_beyond_face([0.3, 0.26, 0.5], face, -1) == pytest.approx(-0.01)
    assert depth_beyond_face([0.3, 0.26, 0.5], face, +1) == pytest.approx(0.01)  # for a muscle B
    assert depth_beyond_face([0.3, 0.0, 1.01], face, -1) == -math.inf  # above the top
    assert depth_beyond_face([1.1, 0.0, 0.5], face, -1) == -math.inf  # past the end


def test_damage_events_count_entries_and_track_depth() -> None:
    x, z = np.meshgrid(np.linspace(0.0, 1.0, 5), np.linspace(0.0, 1.0, 4), indexing="ij")
    faces = {"A": (np.stack([x, np.full_like(x, 0.2), z], axis=-1), -1)}
    detector = MuscleDamageDetector(tolerance=0.002)
    path = [0.199, 0.197, 0.19, 0.195, 0.1995, 0.199, 0.21, 0.18]  # y of the tip, z = 0.5
    for time, y in enumerate(path):
        detector.update(float(time), [0.5, y, 0.5], 2, faces)
    assert detector.count("A") == 2 and detector.count("B") == 0
    first, second = detector.events
    assert first.time == 1.0 and first.exit_time == 4.0 and first.passage == 2
    assert first.max_depth == pytest.approx(0.010)  # 0.199 (1 mm, within tolerance) did not end it
    assert second.exit_time is None and detector.max_depth == pytest.approx(0.020)
    detector.reset()
    assert detector.count() == 0 and detector.max_depth == 0.0


# ---------------------------------------------------------------- in the tissue


def test_a_top_passage_cuts_the_top_links_and_logs_them() -> None:
    tissue = LatticeTissue()
    g = tissue.params.geometry
    for step, x in enumerate(np.linspace(g.x_min - 0.01, g.x_max + 0.01, 300)):
        tissue.time = step * 1e-3
        tissue.cut([x, g.surface_y_at(x, g.top), g.top - 1e-4], passage=0)
    cut = np.array([e.link for e in tissue.cut_events])
    top_links = np.flatnonzero(np.isclose(tissue.link_endpoints()[:, 0, 2], g.top))
    assert sorted(cut) == top_links.tolist() and not tissue.intact[top_links].any()
    assert all(e.passage == 0 for e in tissue.cut_events)
    times = [e.time for e in tissue.cut_events]
    assert times == sorted(times) and len(set(times)) == len(times)  # one link per column, in order
    assert tissue.damage.count() == 0


def test_cut_links_stop_acting_at_once() -> None:
    tissue = LatticeTissue()
    point = np.array(tissue.params.attachment.point)
    for _ in range(50):
        tissue.step(1e-3, point + [0.0, 0.01, 0.0], np.zeros(3))
    stretched = np.flatnonzero(tissue.link_tension > 0.1)
    ends = tissue.link_endpoints()[stretched[0]]
    tissue.cut([ends[0, 0], ends.mean(axis=0)[1], ends[:, 2].min() - 1e-4])
    assert not tissue.intact[stretched[0]]
    tissue.step(1e-3, point + [0.0, 0.01, 0.0], np.zeros(3))
    assert tissue.link_tension[stretched[0]] == 0.0


def test_lifting_the_knife_stops_the_sweep() -> None:
    """From x = 0.2 to 0.6 along y = 0.2 under the tissue: swept, it crosses the valley."""
    swept, lifted = LatticeTissue(), LatticeTissue()
    for tissue in (swept, lifted):
        tissue.cut([0.2, 0.2, 0.2])
    lifted.lift_knife()
    for tissue in (swept, lifted):
        tissue.cut([0.6, 0.2, 0.2])
    assert swept.n_intact < swept.n_links and lifted.n_intact == lifted.n_links


def test_knife_inside_a_muscle_is_damage() -> None:
    tissue = LatticeTissue()
    g = tissue.params.geometry
    x = 0.41  # a column of face nodes (between columns the face is interpolated linearly)
    face_y = g.surface_y_at(x, 0.33) - 0.5 * g.gap  # muscle A's face there
    tissue.cut([x, face_y + 0.5 * g.gap, 0.33])  # in the valley
    assert tissue.damage.count() == 0
    tissue.cut([x, face_y - 0.01, 0.33])  # 10 mm into A
    tissue.cut([x, face_y - 0.01, 0.36])  # above the top: out
    tissue.cut([x, face_y + g.gap + 0.005, 0.33])  # 5 mm into B
    assert [e.muscle for e in tissue.damage.events] == ["A", "B"]
    assert tissue.damage.events[0].max_depth == pytest.approx(0.01, abs=1e-9)
    assert tissue.damage.events[0].exit_time is not None
