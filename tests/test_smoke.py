import numpy as np

from bulletrov.config import load_scenario_dict
from bulletrov.simulation import run_scenario


def test_surge_200n_reaches_table_5_3_speed():
    s = load_scenario_dict({"simulation": {"duration": 40}, "inputs": {"wrench_body": [200, 0, 0, 0, 0, 0]}})
    r = run_scenario(s, engine="reference")
    assert abs(r.data[-1, 7] - 0.78) < 0.02 * 0.78
