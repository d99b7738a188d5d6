"""The recorder streamed to a file: the same result as in memory, and memory flat in the run's length."""

import json
import tracemalloc

import numpy as np

from pyco import scenario as sc
from pyco.paths import scenario_dir
from pyco.recorder import FileStore, Recorder
from pyco.results import Result


def test_a_streamed_run_writes_the_files_of_the_in_memory_recorder(tmp_path):
    # delays, an actuator delay, a supervisor and derived signals; small blocks: many of them, and a partial last one
    scn = sc.load(scenario_dir() / "paper" / "variants" / "edge_landing_safeguards.toml", ["run.end_time=20.0"])
    mem = sc.run(scn)
    streamed = sc.run(scn, recorder=Recorder(block_rows=37, path=tmp_path / "rec.f64"))
    assert isinstance(streamed._store, FileStore) and len(streamed) == len(mem) > 600
    mem.write(tmp_path / "mem", plot=False)
    streamed.write(tmp_path / "streamed", plot=False)
    for name in ("timeseries.csv", "summary.json"):
        assert (tmp_path / "mem" / name).read_bytes() == (tmp_path / "streamed" / name).read_bytes(), name
    np.testing.assert_array_equal(streamed["theta_z"], mem["theta_z"])  # arrays still load on demand
    assert json.loads((tmp_path / "mem" / "summary.json").read_text())["samples"] == len(mem)


def _peak_of_a_streamed_recording(tmp_path, rows: int, n: int = 8) -> int:
    names = [f"c.s{i}" for i in range(n)]
    tracemalloc.start()
    rec = Recorder(block_rows=1024, path=tmp_path / f"r{rows}.f64")
    rec.start(names, 100)
    values = [0.0] * n
    for k in range(rows):
        values[0] = k * 0.5
        values[1] = -k * 0.25
        rec.record(k, values)
    result = Result(rec.store(), 100, None, {}, main={"a": "c.s0", "b": "c.s1"})
    result.to_csv(tmp_path / f"t{rows}.csv", chunk_rows=1024)
    summary = result.summary()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert summary["samples"] == rows and summary["end_time"] == (rows - 1) / 100
    return peak


def test_a_streamed_recording_keeps_its_memory_flat_in_the_run_length(tmp_path):
    short = _peak_of_a_streamed_recording(tmp_path, 5_000)
    long = _peak_of_a_streamed_recording(tmp_path, 100_000)
    in_memory = 100_000 * 9 * 8  # what the long one's rows would hold as float64
    assert long - short < 0.1 * in_memory, (short, long)
    lines = (tmp_path / "t100000.csv").read_text().splitlines()
    assert len(lines) == 100_001 and lines[-1].startswith("999.99,49999.5,-24999.75,")


def test_a_streamed_recording_is_removed_when_the_run_raises(tmp_path, monkeypatch):
    import tempfile

    import pytest

    from pyco.components.controller import DivergenceController

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    step = DivergenceController.step

    def interrupted(self, t, u):
        if t >= 2.0:
            raise KeyboardInterrupt
        return step(self, t, u)

    monkeypatch.setattr(DivergenceController, "step", interrupted)
    scn = sc.load(scenario_dir() / "hover_adaptive.toml", ["run.end_time=5.0"])
    with pytest.raises(KeyboardInterrupt):
        sc.run(scn, recorder=Recorder(stream=True, block_rows=10))  # blocks written before the interrupt
    assert list(tmp_path.glob("pyco-recording-*")) == []


def test_a_temp_folder_that_cannot_take_the_recording_is_one_line(tmp_path, monkeypatch):
    import tempfile

    import pytest

    from pyco.errors import ResourceError

    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "afile" / "temp"))
    rec = Recorder(stream=True, block_rows=2)
    rec.start(["a"], 10)
    rec.sampled(0, [1.0])
    with pytest.raises(ResourceError, match=r"cannot write the recording into the temp folder .*afile/temp: not a dir"):
        rec.sampled(1, [2.0])
