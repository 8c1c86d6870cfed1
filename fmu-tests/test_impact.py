"""The paper's Fig. 4 impact through the packaged FMU with the pythonfmu Mass host: 100 t at
4 km/h into a stop through one draft gear (the other side Rigid) must agree with the core's
impact figures within 1 %, and conserve energy and momentum through the coupler."""

import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scenarios"))

import build_hosts  # noqa: E402
from impact import run as impact  # noqa: E402


@pytest.fixture(scope="module")
def runs(fmu_path):
    build_hosts.build()
    return {gear: impact.simulate(gear, 4.0, coupler_fmu=fmu_path) for gear in impact.GEARS}


@pytest.mark.parametrize("gear", impact.GEARS)
@pytest.mark.parametrize("metric", impact.METRICS)
def test_4kmh_matches_the_core_within_1_percent(runs, gear, metric):
    got = runs[gear]["metrics"][metric]
    expected = impact.EXPECTED_4KMH[gear][metric]
    assert got == pytest.approx(expected, rel=impact.TOLERANCE)


@pytest.mark.parametrize("gear", impact.GEARS)
def test_absorbed_energy_is_what_the_gear_dissipated(runs, gear):
    m = runs[gear]["metrics"]
    # Back at the slack the gear stores nothing: kinetic energy lost = dissipated energy.
    assert m["coupler_dissipated_energy_J"] == pytest.approx(m["absorbed_energy_J"], rel=0.01)
    assert m["max_action_reaction_residual_N"] == 0.0
    # The mass rebounds slower than it came (speed 4 km/h).
    assert 0.0 < m["rebound_speed_mps"] < 4.0 / 3.6
