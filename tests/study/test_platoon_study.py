"""Studies of several vehicles on the deck: ``study.platoons`` and the ``platoon`` preset."""

from __future__ import annotations

import pandas as pd
import pytest

from vbi_env.config import ConfigError
from vbi_env.study import run_study
from vbi_env.study.config import StudyConfig, preset
from vbi_env.study.presets import PLATOON_HEADWAYS

ONE = {"vehicles": ["foton-dumper"]}
TWO = {"vehicles": ["foton-dumper", "foton-dumper"], "headway": 10.0}
SMALL = {"levels": [256e-6], "profiles": 2, "speeds": [10.0]}
ENV = {"dt": 0.002}  # a coarser step: a small, fast crossing (the study's numpy backend)


def test_platoon_preset_is_one_two_and_three_trucks_at_5_to_30_m():
    cfg = preset("platoon")
    sizes = [(len(p["vehicles"]), p.get("headway")) for p in cfg.platoons]
    assert sizes == [(1, None)] + [(n, h) for n in (2, 3) for h in PLATOON_HEADWAYS]
    assert PLATOON_HEADWAYS[0] == 5.0 and PLATOON_HEADWAYS[-1] == 30.0
    assert {v for p in cfg.platoons for v in p["vehicles"]} == {"foton-dumper"}
    quick = cfg.quick()
    assert len(quick.platoons) == 5 and quick.hash == preset("platoon-quick").hash
    assert quick.n_crossings == 5 * len(quick.cells) * quick.profiles
    again = StudyConfig.from_dict(cfg.to_dict())
    assert again == cfg and again.hash == cfg.hash


def test_a_study_without_platoons_keeps_its_layout_and_hash():
    cfg = StudyConfig.from_dict({"study": SMALL})
    assert "platoons" not in cfg.to_dict()["study"]
    assert "platoons" not in cfg.fingerprint()["study"]
    assert cfg.platoon_studies() == []


def test_each_platoon_runs_as_the_study_of_that_vehicle(tmp_path):
    cfg = {"study": {**SMALL, "platoons": [ONE, TWO]}, "env": ENV}
    result = run_study(cfg, out=tmp_path, progress=False, figures=False)
    labels = [label for label, _, _ in result.platoons]
    assert labels == ["foton-dumper", "2x-foton-dumper-10m"]
    for (label, table, sub), expected_n in zip(result.platoons, (1, 2), strict=True):
        alone = run_study(
            {"study": SMALL, "env": {**ENV, "vehicle": table}}, progress=False, figures=False
        )
        assert sub.config.hash == alone.config.hash
        pd.testing.assert_series_equal(sub.runs.daf, alone.runs.daf)
        rows = result.runs[result.runs.platoon == label]
        assert (rows.vehicles == expected_n).all() and len(rows) == 2
        assert (tmp_path / label / "runs.csv").exists()
    # the one truck alone is the plain study of the default vehicle (a table of one vehicle)
    plain = run_study({"study": SMALL, "env": ENV}, progress=False, figures=False)
    assert result.platoons[0][2].config.hash == plain.config.hash
    text = (tmp_path / "report.md").read_text()
    assert "[2x-foton-dumper-10m](2x-foton-dumper-10m/report.md)" in text
    table = pd.read_csv(tmp_path / "platoons.csv", dtype={"headway": str})
    assert list(table.platoon) == labels and list(table.headway.fillna("")) == ["", "10"]
    assert result.computed == 4 and "== 2x-foton-dumper-10m" in result.table()


def test_a_platoon_replaces_a_presets_vehicle_table():
    cfg = StudyConfig.from_dict(
        {"study": {"preset": "paper-table3-calibrated", **SMALL}, "env": {"vehicle": TWO}}
    )
    assert cfg.env["vehicle"] == TWO  # not merged with the preset's {preset, engine} table


@pytest.mark.parametrize(
    ("platoons", "names"),
    [
        ([{**TWO, "headway": 1.0}], "config.study.platoons[0].headway = 1.0"),
        ([{**TWO, "headway": [5.0, 5.0]}], "config.study.platoons[0].headway = [5.0, 5.0]"),
        ([TWO, dict(TWO)], "config.study.platoons[1]"),
        (["foton-dumper"], "config.study.platoons[0] = 'foton-dumper'"),
        ([{"vehicles": ["foton-dumper", "foton-dumpr"], "headway": 5}], "platoons[0].vehicles[1]"),
        ([{"vehicles": []}], "config.study.platoons[0].vehicles = []"),
    ],
)
def test_bad_platoons_are_refused_before_anything_runs(platoons, names, tmp_path):
    with pytest.raises(ConfigError, match="is not allowed") as err:
        run_study({"study": {**SMALL, "platoons": platoons}}, out=tmp_path / "x")
    assert names in str(err.value)
    assert not (tmp_path / "x").exists()


def test_the_headway_figure_draws_each_platoons_mean_daf(tmp_path, monkeypatch):
    """What the figure draws (captured as it is saved): per vehicle count and level, the mean
    1+IM of the runs at each headway, and the one truck alone as a dashed line; none when no
    platoon has more than one vehicle."""
    import matplotlib.figure

    from vbi_env.study.platoon_report import write_platoon_files

    far = {"vehicles": ["foton-dumper"] * 2, "headway": 25.0}
    cfg = {"study": {**SMALL, "platoons": [ONE, TWO, far]}, "env": ENV}
    result = run_study(cfg, progress=False, figures=False)
    drawn = []
    save = matplotlib.figure.Figure.savefig

    def capture(fig, path, **kw):
        drawn.extend((line.get_linestyle(), *line.get_data()) for line in fig.axes[0].lines)
        return save(fig, path, **kw)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    files = write_platoon_files(result, tmp_path)
    assert [f.name for f in files] == ["platoons.csv", "report.md", "fig_platoon_headway.png"]
    assert files[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    runs = result.runs
    (style, x, y), (dashed, _, alone) = drawn
    assert style == "-" and list(x) == [10.0, 25.0]
    expected = [
        runs[runs.platoon == p].daf.mean() for p in ("2x-foton-dumper-10m", "2x-foton-dumper-25m")
    ]
    assert list(y) == pytest.approx(expected, rel=1e-15)
    assert dashed == "--" and alone[0] == pytest.approx(runs[runs.vehicles == 1].daf.mean())
    # only one truck: no figure to draw
    single = run_study(
        {"study": {**SMALL, "platoons": [ONE]}, "env": ENV}, progress=False, figures=False
    )
    (tmp_path / "one").mkdir()
    names = [f.name for f in write_platoon_files(single, tmp_path / "one")]
    assert names == ["platoons.csv", "report.md"]
