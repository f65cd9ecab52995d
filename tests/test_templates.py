"""Loading and validating Action Templates; broken ones are named by file, line and field."""

from __future__ import annotations

from pathlib import Path

import pytest

from action_templates.cli import main
from action_templates.errors import InputError
from action_templates.templates.registry import TEMPLATES_DIR, load_registry, validate_files

GOOD = """\
kind: action_template
name: careful_insert
object: geophone
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
preconditions: ["placed(g, s)", "holding(r, g)"]
effects:
  add: ["inserted(g, s)"]
  delete: ["placed(g, s)"]
process_model:
  model: action_templates.process.insert:Insert
  parameters: {controller: state_space, velocity_mm_s: 20.0}
postconditions: ["depth_error_mm <= depth_tolerance_mm"]
"""


def test_shipped_templates_are_owned_by_their_classes():
    registry = load_registry()
    assert set(registry.classes) == {"geophone", "rover"}  # the vocabulary is shared
    owned = {t.name for t in registry.templates_for(["geophone"])}
    assert owned == {
        "grasp_geophone",
        "imu_realign",
        "place",
        "insert",
        "release_and_check_tilt",
        "reseat",
        "withdraw",
    }
    assert {t.name for t in registry.templates_for(["rover"])} == {
        "drive_to",
        "localise",
        "refill_rack",
    }
    insert = registry.template("insert")
    assert insert.model_parameters.controller == "impedance_ff"
    assert insert.postconditions[0].limit == 3.0
    tilt = registry.template("release_and_check_tilt").postconditions[0]
    assert (tilt.measurement, tilt.limit) == ("tilt_deg", 7.0)  # the class's tilt_limit_deg


def test_a_good_user_template_validates(tmp_path: Path):
    path = tmp_path / "careful_insert.yaml"
    path.write_text(GOOD)
    assert validate_files([path]) == ["careful_insert"]


def _line(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


BROKEN = [
    # (replace this, with that, field, message part, line marker)
    (
        "name: careful_insert",
        "name: careful_insert\ncolour: red",
        "colour",
        "unknown field",
        "colour",
    ),
    (
        '["placed(g, s)", "holding(r, g)"]',
        '["placed(g, s)", "holds(r, g)"]',
        "preconditions[1]",
        "unknown predicate 'holds'",
        "preconditions",
    ),
    (
        '["placed(g, s)", "holding(r, g)"]',
        '["placed(g)", "holding(r, g)"]',
        "preconditions[0]",
        "placed takes 2 arguments",
        "preconditions",
    ),
    (
        "{name: s, type: site}",
        "{name: s, type: crater}",
        "parameters[2].type",
        "unknown type 'crater'",
        "crater",
    ),
    (
        "action_templates.process.insert:Insert",
        "action_templates.process.nowhere:Insert",
        "process_model.model",
        "cannot import",
        "nowhere",
    ),
    (
        "action_templates.process.insert:Insert",
        "action_templates.process.insert:Inserter",
        "process_model.model",
        "has no class 'Inserter'",
        "Inserter",
    ),
    (
        "{controller: state_space, velocity_mm_s: 20.0}",
        "{controller: state_space, speed: 20.0}",
        "process_model.parameters.speed",
        "takes no parameter 'speed'",
        "speed",
    ),
    (
        "{controller: state_space, velocity_mm_s: 20.0}",
        "{controller: state_space, velocity_mm_s: fast}",
        "process_model.parameters.velocity_mm_s",
        "expected float",
        "fast",
    ),
    (
        "{controller: state_space, velocity_mm_s: 20.0}",
        "{controller: pid, velocity_mm_s: 20.0}",
        "process_model.parameters",
        "controller must be one of",
        "pid",
    ),
    (
        '  delete: ["placed(g, s)"]',
        '  delete: ["inserted(g, s)"]',
        "effects.add[0]",
        "contradictory effects",
        "add:",
    ),
    (
        '["depth_error_mm <= depth_tolerance_mm"]',
        '["tilt_deg <= 7"]',
        "postconditions[0]",
        "does not measure 'tilt_deg'",
        "postconditions",
    ),
    (
        '["depth_error_mm <= depth_tolerance_mm"]',
        '["depth_error_mm <= tolerance"]',
        "postconditions[0]",
        "unknown name 'tolerance'",
        "postconditions",
    ),
    ("object: geophone", "object: seismometer", "object", "unknown object class", "object:"),
    ("name: careful_insert", "name: [careful_insert", "yaml", "syntax error", None),
]


@pytest.mark.parametrize(("old", "new", "field", "message", "marker"), BROKEN)
def test_broken_templates_name_file_line_and_field(tmp_path, old, new, field, message, marker):
    assert old in GOOD
    text = GOOD.replace(old, new)
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        validate_files([path])
    error = info.value
    assert error.file == str(path)
    assert error.field == field
    assert message in error.message
    if marker is not None:
        assert error.line == _line(text, marker)


def test_validate_cli_exits_2_with_one_line(tmp_path: Path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text(GOOD.replace("holding(r, g)", "holding(r, g, s)"))
    assert main(["templates", "validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"{path}:8: preconditions[1]: holding takes 2 arguments (holding(rover, geophone)), got 3"
    )
    assert main(["templates", "validate", str(TEMPLATES_DIR)]) == 0


def test_list_and_show(capsys):
    assert main(["templates", "list"]) == 0
    assert "release_and_check_tilt" in capsys.readouterr().out
    assert main(["templates", "show", "imu_realign"]) == 0
    assert "misalignment_deg <= align_tolerance_deg" in capsys.readouterr().out


REPLACEMENT = GOOD.replace("name: careful_insert", "name: careful_insert\nreplaces: insert")


def test_a_replacement_takes_the_place_of_a_shipped_template(tmp_path: Path):
    (tmp_path / "careful_insert.yaml").write_text(REPLACEMENT.replace("]\n", "]\ncost: 2.5\n", 1))
    registry = load_registry([tmp_path])
    assert "insert" not in registry.templates
    assert registry.replaced == {"careful_insert": "insert"}
    careful = registry.template("careful_insert")
    assert careful.replaces == "insert" and careful.header.cost == 2.5
    assert careful.from_user_folder
    assert not registry.template("place").from_user_folder
    assert registry.user_templates() == [careful]
    shipped = load_registry()
    assert shipped.template("insert").header.cost == 1.0 and shipped.replaced == {}
    order = [t.name for t in shipped.templates_for(["geophone"])]
    order[order.index("insert")] = "careful_insert"  # in insert's place
    assert [t.name for t in registry.templates_for(["geophone"])] == order


def test_a_template_of_a_class_in_another_folder_is_loaded(tmp_path: Path):
    (tmp_path / "classes").mkdir()
    (tmp_path / "common").mkdir()
    (tmp_path / "classes" / "probe.yaml").write_text(
        "kind: object_class\nclass: geophone_probe\ndescription: a probe\n"
        "templates: [../common/probe_insert.yaml]\n"
    )
    (tmp_path / "classes" / "vocabulary.yaml").write_text(
        "kind: vocabulary\ntypes: {geophone_probe: geophone}\n"
    )
    (tmp_path / "common" / "probe_insert.yaml").write_text(
        GOOD.replace("careful_insert", "probe_insert").replace(
            "object: geophone", "object: geophone_probe"
        )
    )
    registry = load_registry([tmp_path / "classes"])
    probe = registry.template("probe_insert")
    assert probe.header.object_class == "geophone_probe" and probe.from_user_folder
    assert [t.name for t in registry.templates_for(["geophone_probe"])] == ["probe_insert"]


def test_replacing_an_unknown_template_names_the_replaces_field(tmp_path: Path):
    text = REPLACEMENT.replace("replaces: insert", "replaces: insret")
    path = tmp_path / "careful_insert.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_registry([tmp_path])
    error = info.value
    assert (error.file, error.line, error.field) == (str(path), _line(text, "replaces"), "replaces")
    assert "no template 'insret' to replace (known: " in error.message
    assert "insert" in error.message
    assert str(error).startswith(f"{path}:{error.line}: replaces: no template 'insret'")
    with pytest.raises(InputError, match="replaces: no template 'insret'"):
        validate_files([path])


def test_a_replacement_must_have_the_class_of_the_replaced_template(tmp_path: Path):
    text = REPLACEMENT.replace("replaces: insert", "replaces: drive_to")
    path = tmp_path / "careful_insert.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_registry([tmp_path])
    assert (info.value.line, info.value.field) == (_line(text, "object:"), "object")
    assert "class 'rover' owns" in info.value.message


def test_a_template_replaced_twice_or_a_plain_clash_is_an_error(tmp_path: Path):
    (tmp_path / "a.yaml").write_text(REPLACEMENT)
    (tmp_path / "b.yaml").write_text(REPLACEMENT.replace("careful_insert", "other_insert"))
    with pytest.raises(InputError, match="'insert' was already replaced by 'careful_insert'"):
        load_registry([tmp_path])
    (tmp_path / "b.yaml").unlink()
    text = GOOD.replace("name: careful_insert", "name: insert")
    (tmp_path / "a.yaml").write_text(text)
    with pytest.raises(InputError) as info:
        load_registry([tmp_path])
    assert info.value.field == "name" and info.value.line == _line(text, "name:")
    assert "template 'insert' is also defined in" in info.value.message
    (tmp_path / "a.yaml").write_text(REPLACEMENT.replace("name: careful_insert", "name: place"))
    with pytest.raises(InputError, match="template 'place' is also defined in"):
        load_registry([tmp_path])


def test_a_replacement_may_replace_a_replacement_in_either_file_order(tmp_path: Path):
    second = REPLACEMENT.replace("careful_insert", "gentle_insert").replace(
        "replaces: insert", "replaces: careful_insert"
    )
    (tmp_path / "a.yaml").write_text(second)  # loaded first, applied second
    (tmp_path / "b.yaml").write_text(REPLACEMENT)
    registry = load_registry([tmp_path])
    assert registry.replaced == {"careful_insert": "insert", "gentle_insert": "careful_insert"}
    assert [t.name for t in registry.user_templates()] == ["gentle_insert"]


def test_a_long_postcondition_is_quoted_briefly_with_its_length(tmp_path: Path):
    text = GOOD.replace('["depth_error_mm <= depth_tolerance_mm"]', '["' + "x" * 300 + '"]')
    path = tmp_path / "long.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        validate_files([path])
    message = info.value.message
    assert message.startswith("expected 'measurement <= value'")
    assert message.endswith("… (357 characters)")  # the whole closing parenthesis kept
    assert len(message) < 250
