"""The cell's configuration: one source of defaults, layering, typed groups, clear errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from arms_cell.config import CELL_SPECS, CellParams, load_cell_params
from arms_cell.config.camera import CameraParams
from arms_cell.config.control import PullingControllerParams
from arms_cell.config.document import PAGES, cell_yaml, with_sections, yaml_value
from arms_cell.config.files import parse_assignment, read_parameter_file, write_parameter_file
from arms_cell.config.spec import ParamSpec
from arms_cell.config.tissue import GeometryParams
from arms_cell.errors import ConfigError, ModelFileError

ROOT = Path(__file__).resolve().parents[1]
DEFAULTS = CellParams().values()


def one_line_file(directory: Path, name: str, value: object) -> Path:
    """A parameter file setting one parameter, nested as ROS users write it."""
    path = directory / "one.yaml"
    write_parameter_file(path, {name: value})
    return path


def other_values(spec: ParamSpec) -> list[object]:
    """Values of ``spec`` other than its default that its range allows (the first that the
    group's rules also allow is used)."""
    def scalar(default: object) -> object:
        if isinstance(default, bool):
            return not default
        if spec.choices is not None:
            return next(c for c in spec.choices if c != default)
        if isinstance(default, str):
            return default + "_other"
        step = 1 if isinstance(default, int) else max(abs(default) * 0.1, 1e-3 * ((spec.high or 1.0) - (spec.low or 0.0)))
        up = default + step
        return up if spec.high is None or up <= spec.high else default - step
    if isinstance(spec.default, list):
        if spec.choices is not None:
            return [spec.default[:-1]]
        return [[scalar(spec.default[0]), *spec.default[1:]] if spec.default else [scalar(0.0)]]
    if isinstance(spec.default, int) and not isinstance(spec.default, bool):
        return [scalar(spec.default), spec.default + 2, spec.default + 16]
    return [scalar(spec.default)]


def test_the_committed_cell_yaml_and_the_guide_tables_are_what_the_specs_give() -> None:
    assert (ROOT / "config" / "cell.yaml").read_text() == cell_yaml(), "run `make config`"
    for (begin, _), page in PAGES.items():
        text = (ROOT / page).read_text()
        assert begin in text, f"{page} lost the markers of its generated table"
        assert with_sections(text) == text, f"{page}: run `make config`"


def test_cell_yaml_reads_back_as_the_defaults() -> None:
    assert load_cell_params([ROOT / "config" / "cell.yaml"]) == CellParams()


@pytest.mark.parametrize("value", [1e-06, 5.0e4, 0.0005, -0.1, 2.0, [0.0, 1e-12]])
def test_yaml_values_keep_their_type(tmp_path, value) -> None:
    path = tmp_path / "v.yaml"
    path.write_text(f"/**:\n  ros__parameters:\n    v: {yaml_value(value)}\n")
    assert read_parameter_file(path, "any") == {"v": value}


@pytest.mark.parametrize("spec", CELL_SPECS, ids=lambda s: s.name)
def test_a_one_line_file_changes_only_what_it_names(tmp_path, spec: ParamSpec) -> None:
    for value in other_values(spec):
        try:
            params = load_cell_params([one_line_file(tmp_path, spec.name, value)]).values()
            break
        except ConfigError as error:
            assert spec.name in str(error)  # a rule between parameters refused this one: try the next
    else:
        pytest.fail(f"no other value of {spec.name} is allowed")
    assert params[spec.name] == spec.validate(value)
    assert {k: v for k, v in params.items() if k != spec.name} == {k: v for k, v in DEFAULTS.items() if k != spec.name}


def test_layers_apply_in_order_and_set_comes_last(tmp_path) -> None:
    first = tmp_path / "a.yaml"
    write_parameter_file(first, {"pulling_controller.desired_force": 60.0, "camera.seed": 3})
    second = tmp_path / "b.yaml"
    write_parameter_file(second, {"pulling_controller.desired_force": 80.0})
    params = load_cell_params([first, second], ["camera.seed=5"], experiment=1)
    assert params.pulling_controller.desired_force == 80.0
    assert params.camera.seed == 5
    assert params.experiment == 1 and not params.cutting_controller.online_correction


def test_node_section_overrides_wildcard(tmp_path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    a: {b: 1.0}\n"
        "sim:\n  ros__parameters:\n    a: {b: 2.0}\n"
    )
    assert read_parameter_file(path, "sim") == {"a.b": 2.0}
    assert read_parameter_file(path, "vision") == {"a.b": 1.0}


@pytest.mark.parametrize("text, expected", [
    ("tissue.material.young_modulus=1e5", ("tissue.material.young_modulus", 100000.0)),
    ("camera.seed=12", ("camera.seed", 12)),
    ("sim.gui=true", ("sim.gui", True)),
    ("pulling_controller.force_direction=[0, 1, 0.5]", ("pulling_controller.force_direction", [0, 1, 0.5])),
    ("tissue.backend=pybullet", ("tissue.backend", "pybullet")),
])
def test_assignments_are_read_as_yaml_values(text: str, expected: tuple) -> None:
    assert parse_assignment(text) == expected


def test_a_bad_assignment_is_refused() -> None:
    with pytest.raises(ConfigError, match="an assignment name=value"):
        parse_assignment("tissue.material.young_modulus")


@pytest.mark.parametrize(
    "value, fragment",
    [(-1.0, "in [10, 1e+09]"), ("x", "number"), (float("nan"), "number"), (True, "number")],
)
def test_out_of_range_or_wrong_type_names_parameter_value_range_and_file(tmp_path, value, fragment) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("/**:\n  ros__parameters:\n    tissue:\n      material:\n"
                    f"        young_modulus: {yaml_value(value) if not isinstance(value, str) else value}\n")
    with pytest.raises(ConfigError) as info:
        load_cell_params([path])
    message = str(info.value)
    assert "tissue.material.young_modulus" in message and fragment in message and str(path) in message


def test_a_bad_set_names_the_option() -> None:
    with pytest.raises(ConfigError, match=r"'camera.rate_hz' in --set = 0 is invalid: allowed number in \[0.1, 1000\]"):
        load_cell_params(assignments=["camera.rate_hz=0"])


def test_unknown_parameter_is_rejected_with_its_file(tmp_path) -> None:
    path = one_line_file(tmp_path, "cutting_arm.urdff", "x.urdf")
    with pytest.raises(ConfigError, match=f"'cutting_arm.urdff' in {path}.*a known parameter name"):
        load_cell_params([path])


def test_rules_between_parameters_name_the_parameter_and_the_layer() -> None:
    with pytest.raises(ConfigError, match=r"'tissue.geometry.x_max' in --set = 0.2 .*> x_min = 0.25"):
        load_cell_params(assignments=["tissue.geometry.x_max=0.2"])
    with pytest.raises(ConfigError, match=r"'camera.min_points' in --set = 50 .*<= camera.samples = 40"):
        load_cell_params(assignments=["camera.min_points=50"])
    with pytest.raises(ConfigError, match="'pulling_controller.force_direction'.*non-zero"):
        load_cell_params(assignments=["pulling_controller.force_direction=[0, 0, 0]"])
    with pytest.raises(ConfigError, match=r"'tissue.gravity' in --set = 9.0 .*= sim.gravity = 9.81 with tissue.backend"):
        load_cell_params(assignments=["tissue.backend=pybullet", "tissue.gravity=9.0"])


def test_typed_groups_validate_however_they_are_built() -> None:
    with pytest.raises(ConfigError, match="'rate_hz' = 0 is invalid: allowed number in"):
        CameraParams(rate_hz=0)
    with pytest.raises(ConfigError, match="'outer_y_b'.*muscle B too thin"):
        GeometryParams(outer_y_b=0.21)
    assert CameraParams(rate_hz=60).rate_hz == 60.0 and isinstance(CameraParams(rate_hz=60).rate_hz, float)
    direction = PullingControllerParams(force_direction=[0.0, 0.5, 0.0]).direction
    assert direction.tolist() == [0.0, 1.0, 0.0]


def test_values_and_from_values_are_inverse() -> None:
    changed = dataclasses.replace(CellParams().camera, seed=11)
    params = dataclasses.replace(CellParams(), camera=changed)
    assert CellParams.from_values(params.values()) == params
    assert [spec.name for spec in CELL_SPECS] == list(params.values())


def test_the_pulling_arm_has_its_own_defaults() -> None:
    params = CellParams()
    assert params.pulling_arm.base_position == (0.0, 0.4, 0.0) and params.pulling_arm.urdf == "lwr4_gripper.urdf"
    assert params.cutting_arm.base_position == (0.0, 0.0, 0.0) and params.cutting_arm.urdf == "lwr4_knife.urdf"


def test_missing_or_malformed_parameter_file(tmp_path) -> None:
    with pytest.raises(ModelFileError, match="absent.yaml: parameter file not found"):
        read_parameter_file(tmp_path / "absent.yaml", "sim")
    bad = tmp_path / "bad.yaml"
    bad.write_text("sim: [unclosed\n")
    with pytest.raises(ModelFileError, match="bad.yaml: not valid YAML"):
        read_parameter_file(bad, "sim")
    flat = tmp_path / "flat.yaml"
    flat.write_text("sim:\n  young: 1\n")
    with pytest.raises(ModelFileError, match="no 'ros__parameters'"):
        read_parameter_file(flat, "sim")


def node_file(directory: Path, document: dict) -> Path:
    """A ROS 2 parameter file of the given sections (node name -> its parameter tree)."""
    path = directory / "node.yaml"
    path.write_text(yaml.safe_dump({node: {"ros__parameters": tree} for node, tree in document.items()}))
    return path


@pytest.mark.parametrize("reader", ["cell", "experiment"])
@pytest.mark.parametrize("tree", [{"desired_force": 60.0}, {"pulling_controller.desired_force": 60.0},
                                  {"pulling_controller": {"desired_force": 60.0}}], ids=["relative", "full", "nested"])
def test_a_node_section_gives_that_nodes_parameters_to_the_cell(tmp_path, reader, tree) -> None:
    path = node_file(tmp_path, {"/**": {"run": {"max_sim_time": 3.0}}, "pulling_controller": tree})
    params = load_cell_params([path], node_name=reader)
    assert params.pulling_controller.desired_force == 60.0 and params.run.max_sim_time == 3.0


def test_a_node_section_overrides_the_wildcard_and_the_readers_own_section_overrides_both(tmp_path) -> None:
    path = node_file(tmp_path, {"cell": {"pulling_controller": {"desired_force": 80.0}},
                                "pulling_controller": {"desired_force": 60.0},
                                "/**": {"pulling_controller": {"desired_force": 40.0}}})
    assert load_cell_params([path], node_name="cell").pulling_controller.desired_force == 80.0
    assert load_cell_params([path], node_name="experiment").pulling_controller.desired_force == 60.0


def test_a_bad_value_in_a_node_section_names_the_parameter_the_value_the_file_and_the_section(tmp_path) -> None:
    path = node_file(tmp_path, {"pulling_controller": {"desired_force": -5.0e9}})
    with pytest.raises(ConfigError) as caught:
        load_cell_params([path])
    text = str(caught.value)
    assert caught.value.name == "pulling_controller.desired_force" and caught.value.value == -5.0e9
    assert f"{path}, section 'pulling_controller'" in text and "[0, 300]" in text


def test_a_section_naming_no_node_of_the_cell_is_refused(tmp_path) -> None:
    path = node_file(tmp_path, {"puling_controller": {"desired_force": 60.0}})
    with pytest.raises(ModelFileError, match="section 'puling_controller' names no node of the cell"):
        load_cell_params([path])


@pytest.mark.parametrize("tree, name, allowed", [
    ({"desired_forse": 60.0}, "desired_forse", "did you mean 'pulling_controller.desired_force'"),
    ({"sim.control_period": 0.002}, "sim.control_period", "a parameter of pulling_controller"),
])
def test_a_name_that_is_not_the_nodes_is_refused(tmp_path, tree, name, allowed) -> None:
    path = node_file(tmp_path, {"pulling_controller": tree})
    with pytest.raises(ConfigError) as caught:
        load_cell_params([path])
    assert caught.value.name == name and allowed in caught.value.allowed
    assert caught.value.source == f"{path}, section 'pulling_controller'"
