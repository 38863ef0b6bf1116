"""Every tunable parameter is stated in docs/parameters.md, and bad values are refused."""

from __future__ import annotations

from dataclasses import fields

import pytest

from wmm import params
from wmm.errors import ConfigurationError

PARAM_CLASSES = [getattr(params, name) for name in params.__all__ if name.endswith("Params")]


def test_every_field_is_documented(repo):
    text = (repo / "docs" / "parameters.md").read_text()
    missing = [
        f"{cls.__name__}.{f.name}"
        for cls in PARAM_CLASSES
        for f in fields(cls)
        if f"`{cls.__name__}.{f.name}`" not in text
    ]
    assert not missing, f"not in docs/parameters.md: {missing}"


def test_defaults_construct():
    for cls in PARAM_CLASSES:
        cls()


@pytest.mark.parametrize(
    ("cls", "kwargs", "message"),
    [
        (
            params.ControlParams,
            {"omega_n": -1.0},
            "ControlParams.omega_n must be a finite number > 0",
        ),
        (
            params.ControlParams,
            {"null_damping": -1.0},
            "ControlParams.null_damping must be a finite number >= 0",
        ),
        (params.ControlParams, {"torque_limits": "yes"}, "torque_limits must be true or false"),
        (params.SimParams, {"dt": float("nan")}, "SimParams.dt must be a finite number > 0"),
        (params.SimParams, {"record_every": 0}, "record_every must be an integer >= 1"),
    ],
)
def test_bad_values_name_the_field(cls, kwargs, message):
    with pytest.raises(ConfigurationError, match=message):
        cls(**kwargs)


def test_unknown_keys_are_listed():
    with pytest.raises(
        ConfigurationError, match=r"unknown key\(s\) 'omega'; valid keys: omega_n, zeta"
    ):
        params.check_fields(params.ControlParams, {"omega": 1.0})
