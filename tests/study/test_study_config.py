"""StudyConfig: presets, the example TOML, validation messages."""

from __future__ import annotations

import math

import pytest
from study_support import REPO, SMALL, small

from vbi_env import ConfigError
from vbi_env.study import (
    FIELD_SPEEDS,
    PAPER_LEVELS,
    PRESETS,
    StudyConfig,
    load_config,
    parse_speed,
    plan_chunks,
    preset,
)
from vbi_env.study.config import road_class_of


def test_paper_preset_is_table3():
    cfg = preset("paper-table3")
    assert cfg.levels == PAPER_LEVELS == (0.0, 32e-6, 128e-6, 512e-6, 2048e-6, 8192e-6)
    assert cfg.profiles == 100 and cfg.speeds == (10.0,) and cfg.conventions == ("iso",)
    assert cfg.n_crossings == 600
    env = cfg.resolved_env()
    assert env["bridge"]["name"] == "nguyen-tri-phuong"
    assert env["vehicle"]["name"] == "foton-dumper"
    assert env["road"]["harmonics"] == 1000
    # six cells of 100 crossings, each one vector-env rollout
    chunks = plan_chunks(cfg)
    assert [len(c.seeds) for c in chunks] == [100] * 6
    assert all(c.seeds == tuple(range(100)) for c in chunks)  # common random numbers


def test_example_toml_reproduces_the_preset():
    cfg = load_config(REPO / "examples" / "paper_table3.toml")
    assert cfg.hash == preset("paper-table3").hash
    assert cfg.fingerprint() == preset("paper-table3").fingerprint()


def test_quick_and_presets():
    quick = preset("paper-table3").quick()
    assert quick.profiles == 10 and quick.name == "paper-table3-quick"
    assert quick.hash == preset("paper-table3-quick").hash
    for name in PRESETS:
        assert preset(name).name == name
    cal = preset("paper-table3-calibrated")
    assert "CALIBRATED" in cal.description
    assert cal.resolved_env()["vehicle"]["engine"]["frequency"] > 0
    assert preset("paper-field-speeds").speeds == FIELD_SPEEDS


def test_round_trip_and_hash():
    cfg = small()
    again = StudyConfig.from_dict(cfg.to_dict())
    assert again == cfg and again.hash == cfg.hash
    assert small(name="other", description="x").hash == cfg.hash  # labels do not change results
    assert small(profiles=5).hash != cfg.hash
    assert small(seed=4).hash != cfg.hash
    assert cfg.replace(env={"approach_length": 5.0}).hash != cfg.hash


def test_conventions_all_and_speeds():
    cfg = small(conventions=["all"], speeds=[10, "18 km/h", "20kmh"])
    assert cfg.conventions == ("iso", "paper-literal", "paper-angular")
    assert cfg.speeds == (10.0, 18 / 3.6, 20 / 3.6)
    assert len(cfg.cells) == 3 * 3 * 3
    assert parse_speed("10 m/s") == 10.0
    assert parse_speed("40 km/h") == pytest.approx(11.1111111)
    assert parse_speed(12) == 12.0
    assert [road_class_of(g) for g in PAPER_LEVELS] == ["smooth", "A", "B", "C", "D", "E"]


def test_levels_accept_class_letters():
    cfg = small(levels=["smooth", "C", 1e-3])
    assert cfg.levels == (0.0, 256e-6, 1e-3)


@pytest.mark.parametrize(
    ("study", "env", "match"),
    [
        ({"profles": 3}, {}, r"unknown key 'profles'.*did you mean 'profiles'"),
        ({"profiles": 0}, {}, r"study.profiles = 0 is not allowed: must be an integer >= 1"),
        ({"profiles": -2}, {}, r"profiles = -2"),
        ({"speeds": [0.0]}, {}, r"speeds\[0\] = 0.0 is not allowed: must be > 0"),
        ({"speeds": [-10]}, {}, r"speeds\[0\]"),
        ({"speeds": ["fast"]}, {}, r"speeds\[0\] = 'fast' is not allowed"),
        ({"conventions": ["isoo"]}, {}, r"conventions\[0\] = 'isoo'.*did you mean 'iso'"),
        ({"levels": [-1e-6]}, {}, r"levels\[0\] = -1e-06 is not allowed"),
        ({"levels": [0, 0]}, {}, r"must not repeat"),
        ({"preset": "paper-tabel3"}, {}, r"unknown study preset.*did you mean 'paper-table3'"),
        ({}, {"sped": 3}, r"unknown key 'sped'.*did you mean 'speed'"),
        ({}, {"speed": 3}, r"env.speed = 3 is not allowed: the study sets the speed"),
        ({}, {"road": {"gd": 1e-4}}, r"env.road.gd.*use study.levels"),
        ({}, {"road": {"convention": "iso"}}, r"use study.conventions"),
        ({}, {"road": {"harmonic": 10}}, r"unknown key 'harmonic'.*did you mean 'harmonics'"),
        ({}, {"approach_length": -1.0}, r"approach_length = -1.0 is not allowed"),
        ({}, {"decision_interval": 0.0005}, r"whole multiple"),
        ({}, {"max_episode_time": 1.0}, r"must not be set in a study"),
    ],
)
def test_bad_values_name_the_field(study, env, match):
    data = {"study": {**SMALL["study"], **study}, "env": {**SMALL["env"], **env}}
    with pytest.raises(ConfigError, match=match):
        StudyConfig.from_dict(data)


def test_misplaced_top_level_keys(tmp_path):
    with pytest.raises(ConfigError, match=r"'profiles' .* belongs in the \[study\] table"):
        StudyConfig.from_dict({"profiles": 3})
    with pytest.raises(ConfigError, match=r"'approach_length' .* belongs in the \[env\] table"):
        StudyConfig.from_dict({"approach_length": 3})
    with pytest.raises(ConfigError, match=r"unknown key 'stud'.*did you mean 'study'"):
        StudyConfig.from_dict({"stud": {}})
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\nprofiles = 3\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)
    with pytest.raises(ConfigError, match="cannot read it"):
        load_config(tmp_path / "missing.toml")


def test_cell_kwargs_are_env_and_core_keywords():
    cfg = small()
    kw = cfg.env_kwargs("paper-angular", 512e-6, 10.0)
    assert kw["road"] == {"harmonics": 64, "gd": 512e-6, "convention": "paper-angular"}
    assert kw["speed"] == 10.0
    assert math.isclose(kw["decision_interval"], 0.256)
    assert "decision_interval" not in cfg.core_kwargs("iso", 0.0, 10.0)
