"""Layout goals: per-station literals over ``s`` and network facts, checked at load time."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from action_templates.cli import main
from action_templates.errors import InputError
from action_templates.model.logic import Fact
from action_templates.network.layout import load_layout
from action_templates.paths import WORLDS_DIR

APOLLO = WORLDS_DIR / "apollo14_ase.yaml"


def _write(tmp_path: Path, data: dict, name: str = "layout.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _apollo(**goals: list[str]) -> dict:
    return {**yaml.safe_load(APOLLO.read_text()), **goals}


def _line(path: Path, needle: str) -> int:
    lines = path.read_text().splitlines()
    return next(i for i, line in enumerate(lines, 1) if needle in line)


def test_goals_load_with_their_lines(tmp_path: Path):
    data = _apollo(station_goals=["imaged(s)", "surveyed(s, s)"], goals=["reported(lander)"])
    path = _write(tmp_path, data)
    layout = load_layout(path)
    assert layout.station_goals == ("imaged(s)", "surveyed(s, s)")
    assert layout.goals == ("reported(lander)",)
    assert layout.goal_lines == {
        "station_goals[0]": _line(path, "imaged(s)"),
        "station_goals[1]": _line(path, "surveyed(s, s)"),
        "goals[0]": _line(path, "reported(lander)"),
    }
    assert layout.station_goal_facts("site_G1") == {
        Fact("imaged", ("site_G1",)),
        Fact("surveyed", ("site_G1", "site_G1")),
    }
    assert layout.goal_facts() == {Fact("reported", ("lander",))}
    error = layout.goal_error("station_goals", 1, "unknown predicate 'surveyed'")
    assert isinstance(error, InputError)
    assert str(error) == (
        f"{path}:{_line(path, 'surveyed(s, s)')}: station_goals[1]: unknown predicate 'surveyed'"
    )
    assert layout.goal_error("goals", 0, "x").line == _line(path, "reported(lander)")
    with pytest.raises(KeyError):
        layout.goal_error("goals", 1, "x")


def test_a_layout_without_goals_has_none():
    layout = load_layout(APOLLO)
    assert (layout.station_goals, layout.goals, layout.goal_lines) == ((), (), {})
    assert layout.station_goal_facts("site_G1") == frozenset()
    assert layout.goal_facts() == frozenset()


BROKEN = [
    ({"station_goals": ["imaged(s)", "imaged s"]}, "station_goals[1]", "expected 'predicate("),
    ({"station_goals": ["imaged(g)"]}, "station_goals[0]", "one variable 's'"),
    ({"station_goals": ["placed(g, s)"]}, "station_goals[0]", "got 'g'"),
    ({"station_goals": ["done()"]}, "station_goals[0]", "got no argument"),
    ({"station_goals": ["not imaged(s)"]}, "station_goals[0]", "cannot be negated"),
    ({"goals": ["reported(lander)", "not reported(lander)"]}, "goals[1]", "cannot be negated"),
    ({"goals": ["reported(2nd-lander)"]}, "goals[0]", "is not a name"),
    ({"goals": "reported(lander)"}, "goals", "expected array"),
    ({"station_goals": [3]}, "station_goals[0]", "expected string"),
]


@pytest.mark.parametrize(("goals", "field", "message"), BROKEN)
def test_malformed_goals_exit_2_at_their_line(tmp_path, capsys, goals, field, message):
    path = _write(tmp_path, _apollo(**goals))
    with pytest.raises(InputError) as info:
        load_layout(path)
    error = info.value
    assert (error.file, error.field) == (str(path), field)
    assert message in error.message
    kind, _, index = field.partition("[")  # safe_dump writes one item a line below the key
    assert error.line == _line(path, f"{kind}:") + (int(index[:-1]) + 1 if index else 0)
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == str(error)
