"""Open-loop input schedule."""

import numpy as np

from bulletrov.config import InputsConfig
from bulletrov.inputs import InputSchedule


def test_schedule_is_piecewise_constant_and_keeps_unset_keys():
    cfg = InputsConfig.model_validate({"rpm": [1, 1], "wrench_body": [0, 0, 0, 0, 0, 1],
                                       "schedule": [{"t": 0.5, "rpm": [2, 2]}, {"t": 1.0, "wrench_body": [9] * 6}]})
    s = InputSchedule(cfg, 2, 0.1)
    assert [seg[0] for seg in s.segments] == [0, 5, 10]
    rpm, w = s.at_step(4)
    assert np.all(rpm == 1) and w[5] == 1
    rpm, w = s.at_step(5)
    assert np.all(rpm == 2) and w[5] == 1
    rpm, w = s.at_step(12)
    assert np.all(rpm == 2) and np.all(w == 9)


def test_schedule_entry_at_zero_replaces_the_constants():
    cfg = InputsConfig.model_validate({"rpm": [1, 1], "schedule": [{"t": 0, "rpm": [3, 3]}]})
    s = InputSchedule(cfg, 2, 0.01)
    assert len(s.segments) == 1 and np.all(s.at_step(0)[0] == 3)


def test_live_rpm_takes_over_later_entries_and_a_later_set_ends_it():
    cfg = InputsConfig.model_validate({"rpm": [1, 1], "schedule": [{"t": 0.5, "rpm": [2, 2]},
                                                                   {"t": 1.0, "wrench_body": [9] * 6}]})
    s = InputSchedule(cfg, 2, 0.1)
    live = s.live_rpm(3)
    assert np.all(live == 1)  # the RPM in force at step 3
    live[:] = [7, 8]  # written in place: every step from 3 on, the schedule's later RPM overridden
    assert np.all(s.at_step(2)[0] == 1)
    for k in (3, 5, 12):
        assert s.at_step(k)[0].tolist() == [7, 8]
    assert np.all(s.at_step(12)[1] == 9) and np.all(s.at_step(9)[1] == 0)  # the wrench schedule holds
    s.set(14, rpm=[4, 4])
    live[:] = [0, 0]
    assert s.at_step(14)[0].tolist() == [4, 4] and s.at_step(20)[0].tolist() == [4, 4]
