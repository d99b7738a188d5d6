"""One FMU session for the master and the analyses: started once, closed on every path, failures reported."""

import os
import threading

import pytest

from pyco.errors import PycoError, SimulationError
from pyco.fmu import FmuPlant, FmuSession
from pyco.paths import fmu_path

VERTICAL = fmu_path("VerticalQuadrotor", 2)


def test_a_session_starts_once_and_leaves_nothing_behind():
    s = FmuSession(VERTICAL)
    with s:
        folder = s.unzipped
        assert os.path.isdir(folder) and s.fmu is not None
        with pytest.raises(PycoError, match="started already"):
            s.start()
    assert not os.path.exists(folder) and s.fmu is None


def test_a_plant_refuses_a_second_start_and_can_start_again_after_close():
    plant = FmuPlant(VERTICAL)
    plant.start(0.0)
    first = plant.folder
    with pytest.raises(PycoError, match="started already"):
        plant.start(0.0)
    plant.close()
    assert not os.path.exists(first)
    with plant:
        plant.start(0.0)
        assert plant.folder != first
    assert plant.folder is None


def test_a_failing_initialization_removes_the_unzipped_folder():
    vr = {v.name: v.valueReference for v in FmuPlant(VERTICAL).md.modelVariables}
    s = FmuSession(VERTICAL, parameters={vr["z"]: 1.0})  # an output cannot be set: the FMU refuses
    with pytest.raises(Exception):  # noqa: B017 (FMPy's own exception type)
        s.start()
    assert s.unzipped is not None and not os.path.exists(s.unzipped)


def test_errors_on_close_are_reported_after_everything_was_attempted(monkeypatch):
    s = FmuSession(VERTICAL)
    fmu = s.start()
    freed = []
    real_free = fmu.freeInstance

    def bad_terminate():
        raise RuntimeError("terminate refused")

    monkeypatch.setattr(fmu, "terminate", bad_terminate)
    monkeypatch.setattr(fmu, "freeInstance", lambda: (freed.append(1), real_free()))
    with pytest.raises(SimulationError, match="closing the FMU failed: terminate: terminate refused"):
        s.close()
    assert freed == [1] and not os.path.exists(s.unzipped)


def test_threads_load_fmus_one_at_a_time_and_keep_the_working_folder():
    cwd = os.getcwd()
    errors = []

    def work():
        try:
            for _ in range(3):
                with FmuSession(VERTICAL) as s:
                    s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [] and os.getcwd() == cwd


def test_an_unconverged_trim_is_reported():
    from pyco.analysis.velocity import linearize_fmu

    with pytest.raises(PycoError, match="trim command did not converge"):
        linearize_fmu(3.0, 0.0, parameters={"vz_cmd_max": 0.0})
