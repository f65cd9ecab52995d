"""The ``action-templates soil`` commands, run in-process."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from action_templates.cli import main
from action_templates.soil.empirical import stiffness_force


def test_predict_writes_csv_and_plot_for_every_shipped_soil(tmp_path: Path, capsys):
    out_csv, out_png = tmp_path / "forces.csv", tmp_path / "forces.png"
    code = main(["soil", "predict", "--out", str(tmp_path)])
    assert code == 0
    table = capsys.readouterr().out
    for name in ("basalt_rocks", "clay_particles", "martian_simulant", "lunar_regolith"):
        assert name in table
    rows = list(csv.DictReader(out_csv.open()))
    models = {(r["soil"], r["model"]) for r in rows}
    assert ("basalt_rocks", "dem") in models and ("lunar_regolith", "feme") in models
    assert out_png.stat().st_size > 10_000


def test_predict_compares_models_and_rejects_a_missing_fit(capsys):
    assert (
        main(
            [
                "soil",
                "predict",
                "--soil",
                "martian_simulant",
                "--model",
                "feme",
                "--model",
                "empirical",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "feme" in out and "empirical" in out
    assert main(["soil", "predict", "--soil", "lunar_regolith", "--model", "empirical"]) == 2
    assert "empirical: the soil has no C1, C2" in capsys.readouterr().err
    # Among several soils, one without the model is skipped and said so.
    assert (
        main(
            [
                *("soil", "predict", "--soil", "lunar_regolith", "--soil", "clay_particles"),
                *("--model", "empirical"),
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert "skipped lunar_regolith with empirical" in captured.err
    assert "clay_particles" in captured.out


def test_nfactors_prints_the_check_values(capsys):
    assert main(["soil", "nfactors", "--alpha", "90", "--delta", "20", "--phi", "35"]) == 0
    out = capsys.readouterr().out
    assert "beta  = 16.17" in out and "N_gamma = 4.16" in out
    assert main(["soil", "nfactors", "--alpha", "130", "--delta", "30", "--phi", "40"]) == 2


def test_fit_prints_a_block_that_pastes_into_a_soil_file(tmp_path: Path, capsys):
    depth = np.linspace(0, 0.09, 200)
    rng = np.random.default_rng(3)
    force = stiffness_force(depth, 300.0, 15.0) + rng.normal(0, 0.02, depth.size)
    data = tmp_path / "d.csv"
    data.write_text(
        "depth_m,force_n\n" + "".join(f"{d},{f}\n" for d, f in zip(depth, force, strict=True))
    )
    assert main(["soil", "fit", str(data), "--out", str(tmp_path / "fit")]) == 0
    out = capsys.readouterr().out
    block = yaml.safe_load(out[out.index("empirical:") :])
    assert block["empirical"]["c1_n_m2"] == pytest.approx(300.0, rel=0.05)
    assert block["empirical"]["c2_n_m"] == pytest.approx(15.0, rel=0.05)
    assert (tmp_path / "fit" / "fit.png").is_file()
    assert yaml.safe_load((tmp_path / "fit" / "empirical.yaml").read_text()) == block


def test_fit_reports_a_bad_row_with_its_line(tmp_path: Path, capsys):
    data = tmp_path / "d.csv"
    data.write_text("depth_m,force_n\n0.01,1\n0.02,two\n")
    assert main(["soil", "fit", str(data)]) == 2
    assert capsys.readouterr().err.strip() == f"{data}:3: force_n: not a number: 'two'"
    data.write_text("depth,force_n\n0.01,1\n")
    assert main(["soil", "fit", str(data)]) == 2
    assert "depth_m: missing column" in capsys.readouterr().err


def test_dem_profile_without_yade_says_how_to_install(monkeypatch, tmp_path: Path, capsys):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    code = main(["soil", "dem-profile", "--soil", "basalt_rocks", "--out", str(tmp_path / "t")])
    assert code == 1
    assert "apt-get install yade" in capsys.readouterr().err
