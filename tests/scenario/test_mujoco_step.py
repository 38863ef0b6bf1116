"""``plant: mujoco`` steps MuJoCo dt / timestep times per simulator step: a dt that is not a
whole multiple of MuJoCo's step is the scenario's fault, named at ``simulation.dt`` by
``wmm validate``, not found when the run starts."""

from __future__ import annotations

import pytest
from helpers import free_scenario_text

from wmm.cli import EXIT_BAD_INPUT, EXIT_OK, main
from wmm.errors import ScenarioError
from wmm.params import MujocoParams
from wmm.scenario import load_scenario

STEP = MujocoParams().timestep  # [s]


def _scenario(tmp_path, dt: float, rate: float = 1000.0):
    path = tmp_path / "mj.yaml"
    path.write_text(
        free_scenario_text(
            extra=f"simulation:\n  plant: mujoco\n  dt: {dt!r}\n  control_rate: {rate!r}\n"
        )
    )
    return path


@pytest.mark.parametrize("dt", [STEP / 2, STEP / 5, 2.5 * STEP])
def test_a_dt_that_is_not_a_whole_number_of_mujoco_steps_is_refused(tmp_path, dt):
    rate = 1.0 / (4 * dt) if dt > STEP else 1000.0  # control_rate must divide 1/dt
    path = _scenario(tmp_path, dt, rate)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.key == "simulation.dt" and err.path == str(path) and err.line == 10
    assert "whole multiple of MuJoCo's step" in str(err) and "MujocoParams" not in str(err)


def test_wmm_validate_says_so_with_the_file_and_line(tmp_path, capsys):
    path = _scenario(tmp_path, STEP / 2)
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    assert f"{path}:10: simulation.dt: = 0.00025 s with plant: mujoco" in capsys.readouterr().err


@pytest.mark.parametrize("k", [1, 2, 4])
def test_whole_multiples_pass(tmp_path, k):
    dt = k * STEP
    path = _scenario(tmp_path, dt, 1.0 / (2 * dt) if k > 1 else 1000.0)
    sc = load_scenario(path)
    assert sc.simulation.dt == pytest.approx(dt)
    assert main(["validate", str(path)]) == EXIT_OK


def test_the_reduced_plant_takes_any_dt(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(free_scenario_text(extra="simulation:\n  dt: 0.00025\n"))
    assert load_scenario(path).simulation.dt == pytest.approx(0.00025)
