"""Critical hot-spot temperatures and runaway onset (docs/model.md sections 7.4, 10)."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main
from pbxmat.errors import InputError
from pbxmat.hotspot import (
    FK_CRITICAL,
    HotspotProperties,
    critical_wall_temperature,
    frank_kamenetskii_parameter,
    frank_kamenetskii_temperature,
    half_width_at_half_maximum,
    runaway_onset,
    solve_crack_hotspot,
    transient_critical_temperature,
)
from pbxmat.hotspot.critical import relax
from pbxmat.parameters import load_parameters


@pytest.fixture(scope="module")
def props():
    return HotspotProperties.from_parameters(load_parameters())


@pytest.mark.parametrize("geometry", ["slab", "sphere"])
@pytest.mark.parametrize("size", [1e-4, 1e-3])
def test_transient_solver_recovers_fk_critical_parameter(props, geometry, size):
    """FK theory: zero-order reaction, no melting; the residue is the O(T/T_a) Arrhenius term."""
    fk = props.with_values(L_f=0.0)
    T_w = critical_wall_temperature(fk, geometry, size)
    delta = frank_kamenetskii_parameter(fk, T_w, size)
    assert delta == pytest.approx(FK_CRITICAL[geometry], rel=0.03)


@pytest.mark.parametrize("geometry", ["slab", "sphere"])
def test_fk_temperature_solves_the_critical_condition(props, geometry):
    T = frank_kamenetskii_temperature(props, geometry, 1e-5)
    assert frank_kamenetskii_parameter(props, T, 1e-5) == pytest.approx(FK_CRITICAL[geometry])
    assert frank_kamenetskii_temperature(props, geometry, 1e-4) < T  # larger spots, cooler


def test_transient_critical_is_above_steady_and_falls_with_size(props):
    small = transient_critical_temperature(props, "slab", 1e-6)
    large = transient_critical_temperature(props, "slab", 1e-5)
    assert small > frank_kamenetskii_temperature(props, "slab", 1e-6)
    assert large > frank_kamenetskii_temperature(props, "slab", 1e-5)
    assert large < small


def test_bad_size_is_an_input_error(props):
    with pytest.raises(InputError, match="size"):
        frank_kamenetskii_temperature(props, "slab", -1.0)
    with pytest.raises(InputError, match="geometry"):
        frank_kamenetskii_temperature(props, "cube", 1e-6)


def test_half_width_of_a_gaussian():
    x = np.linspace(0.0, 50e-6, 2001)
    width = 7e-6
    T = 400.0 + 300.0 * np.exp(-(x / width) ** 2)
    assert half_width_at_half_maximum(x, T, 400.0) == pytest.approx(width * math.sqrt(math.log(2)),
                                                                     rel=1e-4)


def test_runaway_onset_is_the_first_restart_that_runs_away(props):
    t = np.linspace(0.0, 300e-6, 151)
    shear = np.full_like(t, 0.25 * 500e6)
    res = solve_crack_hotspot(props, t, shear, 0.5 * shear * 0.5 * np.minimum(t / 200e-6, 1),
                              np.zeros_like(t))
    onset = runaway_onset(props, res)
    assert onset is not None and res.runaway_s is not None
    assert onset.t_s <= res.runaway_s  # friction-driven: the onset comes just before runaway
    before = relax(props, res.mesh, res.states[onset.index - 1], horizon_s=1e-3)
    at = relax(props, res.mesh, res.states[onset.index], horizon_s=1e-3)
    assert at.runaway and not before.runaway
    assert onset.half_width_m is not None and 0.1e-6 < onset.half_width_m < 50e-6
    assert onset.T_fk_K is not None and 400.0 < onset.T_fk_K < props.T_runaway


def test_runaway_onset_of_uniform_heating_matches_adiabatic_explosion_time(props):
    """A uniformly heated slab: the restart runs away within the horizon iff the adiabatic
    explosion time from T_b (quadrature) is shorter than the horizon."""
    rate, horizon = 2e6, 1e-3
    t = np.linspace(0.0, 400e-6, 801)
    res = solve_crack_hotspot(props, t, np.zeros_like(t), np.zeros_like(t),
                              np.full_like(t, rate))
    onset = runaway_onset(props, res, horizon_s=horizon)
    assert onset is not None

    def explosion_time(T):
        grid = np.linspace(T, props.T_runaway, 20001)
        dTdt = props.Q_r / props.c_v * props.Z * np.exp(-props.T_a / grid)
        return np.trapezoid(1.0 / dTdt, grid)

    lo, hi = 400.0, 900.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if explosion_time(mid) < horizon else (mid, hi)
    assert onset.T_K == pytest.approx(lo, abs=rate * (t[1] - t[0]) + 0.5)
    assert onset.t_s < res.runaway_s - 20e-6
    # heat, then cool before the runaway: the last state is cold, the onset is the same
    cooled = np.where(t < onset.t_s + 5e-6, rate, -5e6)
    res = solve_crack_hotspot(props, t, np.zeros_like(t), np.zeros_like(t), cooled)
    assert res.runaway_s is None
    again = runaway_onset(props, res, horizon_s=horizon)
    assert again is not None and again.index == onset.index


@pytest.mark.parametrize("second", [0.8, 1.3])
def test_runaway_onset_is_the_brute_force_first_running_state(props, second):
    """Against brute force (every output state restarted): friction that comes and goes twice
    (sliding at 0.8 m/s for 40 us, then at ``second`` m/s from 100 to 160 us), so that the face
    heats, cools and heats again.  At 0.8 m/s no state runs away (the envelope of the states
    decides it), at 1.3 m/s the second heating does."""
    t = np.linspace(0.0, 200e-6, 101)
    speed = np.where(t < 40e-6, 0.8, 0.0) + np.where((t > 100e-6) & (t < 160e-6), second, 0.0)
    res = solve_crack_hotspot(props, t, np.full_like(t, 75e6), 0.5 * 75e6 * speed,
                              np.zeros_like(t))
    running = [relax(props, res.mesh, res.states[i], horizon_s=1e-3).runaway
               for i in range(res.t.size)]
    onset = runaway_onset(props, res)
    assert any(running) == (second > 1.0)
    if any(running):
        assert onset is not None and onset.index == running.index(True)
        assert res.t[onset.index] > 100e-6
    else:
        assert onset is None


def test_no_onset_for_a_mild_history(props):
    t = np.linspace(0.0, 100e-6, 51)
    res = solve_crack_hotspot(props, t, np.full_like(t, 0.25 * 50e6),
                              np.full_like(t, 0.5 * 0.25 * 50e6 * 0.1), np.zeros_like(t))
    assert res.runaway_s is None
    assert runaway_onset(props, res) is None


def test_cli_critical_temperature_json_and_errors():
    runner = CliRunner()
    out = runner.invoke(main, ["critical-temperature", "--geometry", "sphere", "--size", "1e-5",
                               "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert set(data) == {"geometry", "size_m", "T_fk_K", "T_transient_K", "sundials_warnings"}
    assert data["T_transient_K"] > data["T_fk_K"] > 300.0
    bad = runner.invoke(main, ["critical-temperature", "--size", "0"])
    assert bad.exit_code == 2
    assert len(bad.output.strip().splitlines()) == 1 and "size" in bad.output


def test_uniform_profile_has_no_half_width(props):
    t = np.linspace(0.0, 400e-6, 201)
    res = solve_crack_hotspot(props, t, np.zeros_like(t), np.zeros_like(t), np.full_like(t, 2e6))
    onset = runaway_onset(props, res)
    assert onset is not None and onset.half_width_m is None and onset.T_fk_K is None
