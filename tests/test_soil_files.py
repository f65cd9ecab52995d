"""The shipped soil files and the strict loader's errors on bad files."""

from __future__ import annotations

import subprocess
import sys

import pytest

from action_templates.cli import main
from action_templates.errors import InputError
from action_templates.soil.parameters import GRAVITY_M_S2, load_soil, resolve_soil

TABLE_1 = {
    "basalt_rocks": (232.0, 12.3),
    "clay_particles": (444.5, 23.9),
    "martian_simulant": (269.9, 9.7),
}


@pytest.mark.parametrize("name", ["basalt_rocks", "clay_particles", "martian_simulant"])
def test_paper_soils_carry_table_1(name: str):
    soil = resolve_soil(name)
    assert soil.empirical is not None
    assert (soil.empirical.c1_n_m2, soil.empirical.c2_n_m) == TABLE_1[name]
    assert soil.gravity_m_s2 == GRAVITY_M_S2["earth"]
    assert soil.sources


def test_preferred_models_follow_the_paper():
    assert resolve_soil("basalt_rocks").preferred_model == "dem"
    assert resolve_soil("clay_particles").preferred_model == "feme"
    assert resolve_soil("martian_simulant").preferred_model == "feme"
    lunar = resolve_soil("lunar_regolith")
    assert lunar.gravity_m_s2 == pytest.approx(1.62519)
    assert lunar.unit_weight_n_m3 == pytest.approx(1500 * 1.62519)


def test_numeric_gravity_is_accepted(soil_dict, write_soil):
    soil_dict["gravity"] = 3.5
    assert load_soil(write_soil(soil_dict)).gravity_m_s2 == 3.5


def _error(path) -> InputError:
    with pytest.raises(InputError) as info:
        load_soil(path)
    return info.value


def _line_of(path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.mark.parametrize(
    ("change", "field", "message"),
    [
        ({"colour": "red"}, "colour", "unknown field"),
        ({"density_kg_m3": -5}, "density_kg_m3", "less than or equal to the minimum"),
        ({"density_kg_m3": "heavy"}, "density_kg_m3", "expected number, got str"),
        ({"friction_angle_deg": 75}, "friction_angle_deg", "greater than the maximum of 70"),
        ({"gravity": "jupiter"}, "gravity", "earth, moon, mars or a positive number"),
        ({"gravity": -1.0}, "gravity", "earth, moon, mars or a positive number"),
        ({"grain_diameter_mm": [2, 0.5]}, "grain_diameter_mm", "min > max"),
        ({"grain_diameter_mm": [0.5]}, "grain_diameter_mm", "too short"),
        ({"empirical": {"c1_n_m2": 1.0, "c2": 2.0}}, "empirical.c2", "unknown field"),
        ({"preferred_model": "magic"}, "preferred_model", "is not one of"),
        ({"sources": []}, "sources", "should be non-empty"),
    ],
)
def test_bad_values_name_file_line_and_field(soil_dict, write_soil, change, field, message):
    soil_dict.update(change)
    path = write_soil(soil_dict)
    error = _error(path)
    assert error.file == str(path)
    assert error.field == field
    assert message in error.message
    assert error.line == _line_of(path, field.split(".")[-1].split("[")[0] + ":")


def test_missing_field_is_reported(soil_dict, write_soil):
    del soil_dict["cohesion_pa"]
    error = _error(write_soil(soil_dict))
    assert "missing required field 'cohesion_pa'" in error.message


def test_yaml_syntax_error_gives_its_line(write_soil):
    path = write_soil("name: x\ndensity_kg_m3: [1, 2\ncohesion_pa: 3\n")
    error = _error(path)
    assert error.field == "yaml"
    assert error.line in (2, 3)
    assert "syntax error" in error.message


def test_duplicate_key_is_an_error(write_soil, soil_dict):
    path = write_soil(soil_dict)
    path.write_text(path.read_text() + "cohesion_pa: 7\n")
    error = _error(path)
    assert (error.field, error.message) == ("cohesion_pa", "duplicate key")
    assert error.line == len(path.read_text().splitlines())


def test_unknown_soil_name_lists_the_shipped_ones():
    with pytest.raises(InputError, match="shipped: basalt_rocks"):
        resolve_soil("moon_cheese")


def test_cli_reports_a_bad_soil_in_one_line_with_exit_2(soil_dict, write_soil, capsys):
    soil_dict["friction_angle_deg"] = 95
    path = write_soil(soil_dict)
    assert main(["soil", "predict", "--soil", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    line = _line_of(path, "friction_angle_deg:")
    assert err.startswith(f"{path}:{line}: friction_angle_deg: ")
    assert "\n" not in err


def test_no_traceback_reaches_the_user(write_soil):
    path = write_soil("name: [unclosed\n")
    proc = subprocess.run(
        [sys.executable, "-m", "action_templates", "soil", "predict", "--soil", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"{path}:")


def test_experiment_errors_are_one_line_too(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "action_templates", "experiment", "--soil", "moon_cheese"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("moon_cheese: soil: unknown soil")
    assert len(proc.stderr.strip().splitlines()) == 1
