import math

import pytest

from pytest_drt.settings import SETTING_NAMES, SETTINGS, Settings, SettingsError, make_settings, parse_ini
from pytest_drt.strategy_registry import strategies


def test_defaults_are_the_papers():
    settings = make_settings(budget=130)
    assert settings == Settings(budget=130.0)
    assert settings.grid == (9, 9)
    assert settings.region == (0.0, 0.0, 100.0, 100.0)
    assert settings.start == (0.0, 50.0) and settings.goal == (100.0, 50.0)
    assert (settings.iterations, settings.seed, settings.strategy) == (200, 0, "drt")
    assert (settings.delta, settings.delta_prime, settings.initial, settings.explore) == (0.1, 0.05, 0.5, False)


def test_start_and_goal_follow_the_region():
    settings = make_settings(budget=10, region=(10, 20, 30, 60))
    assert settings.start == (10.0, 40.0) and settings.goal == (30.0, 40.0)
    assert make_settings(budget=10, region=(50, 20)).region == (0.0, 0.0, 50.0, 20.0)


@pytest.mark.parametrize(
    "name, value, allowed",
    [
        ("budget", 0, "a number > 0"),
        ("budget", -3, "a number > 0"),
        ("budget", math.nan, "a number > 0"),
        ("budget", "130", "a number > 0"),
        ("budget", True, "a number > 0"),
        ("iterations", 0, "a whole number >= 1"),
        ("iterations", 2.5, "a whole number >= 1"),
        ("grid", (9, 0), "(rows, cols): two whole numbers >= 1"),
        ("grid", 9, "(rows, cols)"),
        ("grid", (9, 9, 9), "(rows, cols)"),
        ("grid", (9.0, 9), "(rows, cols)"),
        ("region", (100, 0), "width and height > 0"),
        ("region", (0, 0, math.inf, 100), "finite numbers"),
        ("region", (1, 2, 3), "(width, height)"),
        ("start", (-1, 50), "inside the region [0, 100] x [0, 100]"),
        ("goal", (50, 101), "inside the region"),
        ("goal", (50,), "a point (x, y)"),
        ("seed", -1, "a whole number >= 0"),
        ("seed", 1.5, "a whole number >= 0"),
        ("strategy", "cma", "one of 'drt', 'random', 'cem', 'guided', 'hypothesis'"),
        ("batch", 0, "a whole number >= 1 (layouts a batch strategy proposes at once"),
        ("elite", 0, "a number in (0, 1] (the fraction of a cem batch"),
        ("elite", 1.5, "a number in (0, 1]"),
        ("smoothing", -0.1, "a number in (0, 1]"),
        ("epsilon", 0.5, "a number in [0, 0.5) (cem keeps every cell's probability in [epsilon, 1 - epsilon])"),
        ("delta", 1.5, "a number in [0, 1]"),
        ("delta_prime", -0.1, "a number in [0, 1]"),
        ("initial", 2, "a number in [0, 1]"),
        ("explore", "yes", "True or False"),
        ("shrink", 1, "True or False"),
        ("shrink_calls", -1, "a whole number >= 0"),
        ("shrink_calls", 2.5, "a whole number >= 0"),
        ("shrink_time", 0, "a number of seconds > 0"),
        ("shrink_time", float("nan"), "a number of seconds > 0"),
    ],
)
def test_a_bad_value_names_the_setting_the_value_and_what_is_allowed(name, value, allowed):
    options = {"budget": 130, name: value}
    with pytest.raises(SettingsError) as caught:
        make_settings(**options)
    error = caught.value
    assert error.name == name
    assert allowed in str(error)
    assert f"{name}={value!r} is not allowed" in str(error)


@pytest.mark.parametrize(
    "options, expected",
    [
        (
            {"batch": 20},
            "batch must be given only with strategy='random', 'cem' or 'guided' (strategy='drt' reads initial,",
        ),
        ({"elite": 0.1}, "elite must be given only with strategy='cem' (strategy='drt' reads"),
        ({"strategy": "cem", "delta": 0.2}, "delta must be given only with strategy='drt' (strategy='cem' reads"),
        ({"strategy": "hypothesis", "initial": 0.3}, "(strategy='hypothesis' reads none of them)"),
    ],
)
def test_a_parameter_the_strategy_does_not_read_is_an_error(options, expected):
    with pytest.raises(SettingsError) as caught:
        make_settings(budget=130, **options)
    assert expected in str(caught.value)


def test_each_strategy_takes_its_own_parameters():
    assert make_settings(budget=130, strategy="random", initial=0.2, batch=3).batch == 3
    assert make_settings(budget=130, strategy="cem", batch=10, elite=0.1, smoothing=0.5, epsilon=0.1).elite == 0.1
    assert make_settings(budget=130, initial=0.3, delta=0.2, delta_prime=0.1).delta == 0.2


def test_an_unknown_setting_suggests_the_closest():
    with pytest.raises(SettingsError, match=r"budgt=130 is not a setting: did you mean 'budget'\?") as caught:
        make_settings(budgt=130)
    assert caught.value.unknown
    assert ", ".join(SETTING_NAMES) in str(caught.value)


def test_budget_is_required_and_may_be_infinite():
    with pytest.raises(SettingsError) as missing:
        make_settings(iterations=3)
    assert str(missing.value) == (  # not "budget=None is not allowed": nobody wrote it (user trial 19)
        "budget was not given: budget must be a number > 0, the longest acceptable path length (or give ratio=k "
        "instead)"
    )
    assert make_settings(budget=math.inf).budget == math.inf
    assert make_settings(budget=None, ratio=1.1).budget == math.inf  # the reference's "then math.inf"
    with pytest.raises(SettingsError, match=r"budget=None is not allowed"):
        make_settings(budget=None)


def test_to_dict_is_plain_data():
    data = make_settings(budget=130, grid=[4, 5]).to_dict()
    assert data["grid"] == [4, 5] and data["region"] == [0.0, 0.0, 100.0, 100.0]
    assert set(data) == set(SETTING_NAMES)


def test_every_strategy_has_a_factory():
    assert all(callable(entry.load()) for entry in strategies().values())


def test_the_report_schema_holds_the_registrys_settings():
    import json

    from pytest_drt.reference import SCHEMA, schema_text
    from pytest_drt.settings import settings_schema

    schema = json.loads(SCHEMA.read_text())
    assert schema["$defs"]["campaign"]["properties"]["settings"] == settings_schema()
    assert schema_text(SCHEMA.read_text()) == SCHEMA.read_text(), "regenerate: python -m pytest_drt.reference"


def test_every_default_passes_its_own_check():
    for name, entry in SETTINGS.items():
        if name != "budget":
            assert entry.check(entry.default) == entry.default, name


@pytest.mark.parametrize("name", [name for name in SETTING_NAMES if SETTINGS[name].ini])
def test_every_ini_text_of_a_default_reads_back(name):
    entry = SETTINGS[name]
    if name in ("budget", "batch"):
        return
    text = {tuple: lambda v: ",".join(map(str, v)), bool: str}.get(type(entry.default), str)(entry.default)
    reader = {"strategy": next((e.name for e in strategies().values() if name in e.parameters), "drt")}
    assert make_settings(budget=1, **{**reader, name: parse_ini(name, text)}) == make_settings(budget=1, **reader)


@pytest.mark.parametrize(
    "name, text, value",
    [
        ("grid", "9x12", (9, 12)),
        ("grid", "9, 12", (9, 12)),
        ("region", "0 0 50 60", (0, 0, 50, 60)),
        ("start", "0,2.5", (0, 2.5)),
        ("budget", "130.5", 130.5),
        ("budget", "inf", math.inf),
        ("budget", "math.inf", math.inf),  # the docs' spelling (user trial 19)
        ("timeout", " math.inf ", math.inf),
        ("grid", "(6, 12)", (6, 12)),  # as Python writes a pair (user trial 19)
        ("region", "[0, 0, 200, 100]", (0, 0, 200, 100)),
        ("iterations", "40", 40),
        ("explore", "True", True),
        ("explore", "off", False),
        ("strategy", " random ", "random"),
        ("strategy", "cem", "cem"),
        ("batch", "40", 40),
        ("elite", "0.1", 0.1),
        ("iterations", "many", "many"),
    ],
)
def test_parse_ini(name, text, value):
    assert parse_ini(name, text) == value


def test_exports_match_all():
    import pytest_drt

    assert sorted(pytest_drt.__all__) == sorted(pytest_drt._EXPORTS)
    for name in pytest_drt.__all__:
        assert getattr(pytest_drt, name) is not None


def test_a_misspelt_strategy_suggests_the_closest():
    with pytest.raises(SettingsError, match=r"is not allowed: did you mean 'cem'\? strategy must be one of 'drt', "):
        make_settings(budget=1, strategy="cme")


@pytest.mark.parametrize(
    ("fail_on", "meant"),
    [("colision", "collision"), (("collision", "budgte"), "budget"), (["timeout", "no-path"], "no_path")],
)
def test_a_misspelt_verdict_kind_in_fail_on_suggests_the_closest(fail_on, meant):
    with pytest.raises(
        SettingsError, match=rf"is not allowed: did you mean '{meant}'\? fail_on must be a verdict kind"
    ):
        make_settings(budget=1, fail_on=fail_on)


@pytest.mark.parametrize("fail_on", [("qqq",), 5, [None], ()])
def test_a_fail_on_with_nothing_close_suggests_nothing(fail_on):
    with pytest.raises(SettingsError, match="fail_on must be a verdict kind") as caught:
        make_settings(budget=1, fail_on=fail_on)
    assert "did you mean" not in str(caught.value)
