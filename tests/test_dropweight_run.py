"""A run's summary and outputs when point results are present (driver-shaped stand-ins)."""

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pbxmat.dropweight.column import simulate_column
from pbxmat.dropweight.points import extract_point_histories
from pbxmat.dropweight.run import DropWeightRun, summarise, write_outputs
from pbxmat.material.elastic import ElasticTablet
from pbxmat.parameters import load_parameters


@pytest.fixture(scope="module")
def parts():
    params = load_parameters()
    column = simulate_column(params, 4.5, ElasticTablet(params),
                             cells=8, duration=20e-6)
    histories = extract_point_histories(column, params)
    points = {}
    for k, (name, h) in enumerate(histories.items()):
        hist = pd.DataFrame({"time [s]": h.time, "pressure [Pa]": h.pressure,
                             "von_mises [Pa]": h.von_mises, "damage [-]": 0.0 * h.time,
                             "crack_radius [m]": 6e-5 + 0.0 * h.time,
                             "T_crack [K]": 293.0 + k + 1e-6 * h.time,
                             "T_bulk [K]": 293.0 + 0.0 * h.time,
                             "reaction_fraction [-]": 0.0 * h.time,
                             "friction_heat [J/m^3]": 1e3 * h.time / h.time[-1],
                             "crack_work [J/m^3]": 2e3 * h.time / h.time[-1]})
        # the driver's summary key (pbxmat.point.driver): the point's first critical event, or None
        event = {"time_s": 1.5e-5, "mechanism": "wall", "T_K": 760.0, "T_fk_K": 650.0}
        points[name] = SimpleNamespace(history=hist, summary={
            "hotspot_ignition": event if name == "F" else None})
    return column, histories, points


def test_summary_takes_the_point_results(parts):
    column, histories, points = parts
    s = summarise(column, histories, points)
    assert s["point_integration"] == "driver"
    assert s["points"]["F"]["ignited"] is True and s["points"]["F"]["ignition_time_s"] == 1.5e-5
    assert s["points"]["F"]["ignition_mechanism"] == "wall"
    assert s["points"]["A"]["ignited"] is False and s["points"]["A"]["ignition_time_s"] is None
    assert s["points"]["C"]["peak_T_crack_K"] == pytest.approx(295.0, abs=1e-3)
    assert s["points"]["C"]["hotspot_friction_heat_J_m3"] == pytest.approx(1e3)
    assert s["points"]["C"]["crack_work_J_m3"] == pytest.approx(2e3)
    p = histories["B"].pressure
    assert s["points"]["B"]["peak_pressure_Pa"] == pytest.approx(p.max())
    assert s["points"]["B"]["time_peak_pressure_s"] == histories["B"].time[np.argmax(p)]
    first = histories["B"].time[np.argmax(p > 1e6)]
    assert s["points"]["B"]["first_stress_arrival_s"] == first


def test_outputs_with_points(parts, tmp_path):
    column, histories, points = parts
    run = DropWeightRun(column, histories, points, summarise(column, histories, points))
    names = write_outputs(run, tmp_path / "out")
    assert {"points.csv", "points_pressure_von_mises.png", "points_hotspot_temperature.png",
            "crack_friction.png", "summary.json", "column.csv", "energy.csv",
            "point_inputs.csv"} <= set(names)
    table = pd.read_csv(tmp_path / "out" / "points.csv")
    assert list(table.columns[:2]) == ["time [s]", "point"]
    assert sorted(table["point"].unique()) == list("ABCDEFG")
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["points"]["F"]["ignited"]
