"""Every shipped scenario loads and runs; sensor and control runs are deterministic too."""

import pytest

from bulletrov.cli import main
from bulletrov.resources import data_dir, shipped_names
from bulletrov.yamlio import read_mapping


@pytest.mark.parametrize("name", shipped_names("scenarios"))
def test_shipped_scenario_runs(name, tmp_path):
    assert main(["run", name, "--out", str(tmp_path / name), "--no-plots", "--no-progress",
                 "--set", "simulation.duration=2"]) == 0
    out = tmp_path / name
    several = read_mapping(data_dir("scenarios") / f"{name}.yaml").get("vehicles")
    for folder in ([out / v["name"] for v in several] if several else [out]):  # several vehicles: one folder each
        assert (folder / "timeseries.csv").is_file()


def test_sensor_and_control_runs_are_byte_identical(tmp_path):
    for d in ("a", "b"):
        assert main(["run", "seabed_sensors", "--out", str(tmp_path / d), "--no-plots", "--no-progress",
                     "--set", "simulation.duration=5"]) == 0
        assert main(["run", "thesis_scenario_1", "--out", str(tmp_path / ("c" + d)), "--no-plots", "--no-progress",
                     "--set", "simulation.duration=5"]) == 0
    for f in ("timeseries.csv", "sensors/imu.csv", "sensors/dvl.csv", "sensors/usbl.csv"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    assert (tmp_path / "ca/timeseries.csv").read_bytes() == (tmp_path / "cb/timeseries.csv").read_bytes()
