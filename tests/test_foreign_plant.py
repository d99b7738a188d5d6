"""A plant FMU from another tool in the paper's loop: ``[plant] fmu_variables`` and ``fmu_parameters``.

The plant is the paper's vertical point mass with quadratic drag (tests/data/ForeignPlant.py),
exported here by pythonfmu (FMI 2.0 Co-Simulation) under foreign names: input ``F_thrust``,
outputs ``altitude``, ``climb_rate``, ``accel``, parameters ``mass``, ``gravity``, ``h0``, ...
It integrates with its own RK4 (substeps of at most 1 ms), written from the paper's equations,
not from pyco's plant; the shipped plant (modelica/QuadrotorOF/VerticalQuadrotor.mo, exported by
pyco, Dormand-Prince at a tolerance of 1e-10) is the reference.

Why the detection is compared with a small observer noise.  In ``fixed_gain_landing`` as
shipped (``noise_std = 0``) nothing but the integrators' round-off seeds the self-induced
oscillation, so its detection height is ill-conditioned: the shipped plant itself detects
millimetres away when its z0 moves by 1e-12 m (asserted below).  A noise of 1e-8 1/s on theta
(seeded by the scenario's seed: the same sequence in both runs) seeds the oscillation above
that round-off; then the two plants' detections agree far inside 1 mm.  Without noise the
trajectories agree to 1e-8 m until the oscillation grows, and both detect at the same sample.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import one_error_line, pyco_main

from pyco import scenario
from pyco.errors import ScenarioError
from pyco.paths import fmu_path, scenario_path

DATA = Path(__file__).parent / "data"

#: pyco's names -> the foreign FMU's
VARIABLES = {"thrust": "F_thrust", "z": "altitude", "vz": "climb_rate", "az": "accel"}
PARAMETERS = {
    "m": "mass",
    "g": "gravity",
    "rho": "air_density",
    "C_D": "drag_coefficient",
    "A": "area",
    "wind_mean": "wind",
    "z0": "h0",
    "vz0": "v0",
}
#: the observer noise that seeds the oscillation above the integrators' round-off (see the module)
SEEDING_NOISE = 1e-8


@pytest.fixture(scope="module")
def foreign_fmu(tmp_path_factory) -> Path:
    """The foreign plant built by pythonfmu (no compiler, no download) into a temporary folder."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("foreign")
    return Path(FmuBuilder.build_FMU(DATA / "ForeignPlant.py", dest=out))


def _toml(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _mapped(tmp_path: Path, fmu: Path, variables=None, parameters=None, name="foreign.toml") -> Path:
    """``fixed_gain_landing`` as shipped, its ``[plant]`` table the foreign FMU with the mapping."""
    text = scenario_path("fixed_gain_landing").read_text()
    plant = (
        f'fmu = "{fmu}"\n'
        f"fmu_variables = {_toml(VARIABLES if variables is None else variables)}\n"
        f"fmu_parameters = {_toml(PARAMETERS if parameters is None else parameters)}\n"
    )
    text, n = re.subn(r'\[plant\]\nfmu = "VerticalQuadrotor"\n', "[plant]\n" + plant, text)
    assert n == 1
    path = tmp_path / name
    path.write_text(text)
    return path


def _run(path, *overrides):
    return scenario.run(scenario.load(path, list(overrides)))


def test_the_foreign_plant_detects_within_a_millimetre_of_the_shipped_plant(tmp_path, foreign_fmu):
    noise = f"observer.noise_std={SEEDING_NOISE!r}"
    shipped = _run(scenario_path("fixed_gain_landing"), noise).summary()
    foreign = _run(_mapped(tmp_path, foreign_fmu), noise).summary()
    # the comparison is well-conditioned: with the seeding noise, 1e-12 m of z0 moves the detection by < 1 um
    moved = _run(scenario_path("fixed_gain_landing"), noise, "plant.parameters.z0=10.000000000001").summary()
    assert moved["detection_height"] == pytest.approx(shipped["detection_height"], abs=1e-6)
    assert shipped["stop_reason"] == foreign["stop_reason"] == "detector"
    assert foreign["detection_time"] == pytest.approx(shipped["detection_time"], abs=1e-9)
    assert foreign["detection_height"] == pytest.approx(shipped["detection_height"], abs=1e-3)
    # the record names the user's plant FMU
    assert foreign["settings"]["fmus"]["plant"]["model"] == "ForeignPlant"
    assert foreign["settings"]["plant"] == "ForeignPlant"


def test_without_noise_the_trajectories_agree_until_the_oscillation_and_detect_at_one_sample(tmp_path, foreign_fmu):
    shipped = _run(scenario_path("fixed_gain_landing"))
    foreign = _run(_mapped(tmp_path, foreign_fmu))
    np.testing.assert_array_equal(shipped.time, foreign.time)
    before = shipped.time <= 14.0  # the oscillation seeded by round-off grows after about 14.5 s
    np.testing.assert_allclose(foreign["z"][before], shipped["z"][before], rtol=0, atol=1e-8)
    np.testing.assert_allclose(foreign["vz"][before], shipped["vz"][before], rtol=0, atol=1e-8)
    a, b = shipped.summary(), foreign.summary()
    assert a["stop_reason"] == b["stop_reason"] == "detector"
    assert a["detection_time"] == b["detection_time"]


def test_without_noise_the_detection_height_is_set_by_round_off():
    """Why the detection is compared with a seeding noise: the shipped plant against itself."""
    base = _run(scenario_path("fixed_gain_landing")).summary()["detection_height"]
    moved = _run(scenario_path("fixed_gain_landing"), "plant.parameters.z0=10.000000000001").summary()
    assert abs(moved["detection_height"] - base) > 1e-3


def test_the_foreign_plant_is_read_by_pycos_names(tmp_path, foreign_fmu):
    system = scenario.build(scenario.load(_mapped(tmp_path, foreign_fmu)))
    plant = system.plant
    assert plant.inputs == ("thrust",)
    assert set(plant.outputs) == {"z", "vz", "az"}
    assert plant.parameter("m") == 1.0 and plant.parameter("z0") == 10.0  # the scenario's values
    assert plant.parameter("g") == 9.81  # the FMU's start value of gravity
    assert plant.has_parameter("m") and not plant.has_parameter("mass")
    # the parameters by the names [plant] parameters takes (a sweep's units are read by them)
    from pyco.scenario.load import plant_parameters

    params = plant_parameters(scenario.load(_mapped(tmp_path, foreign_fmu)))
    assert params["z0"].name == "h0" and params["m"].name == "mass" and "h0" not in params


# -- every mapping error one line, naming the FMU and the variable -----------------------------
@pytest.mark.parametrize(
    "variables, parameters, key, message",
    [
        ({**VARIABLES, "height": "altitude"}, None, "fmu_variables", r"ForeignPlant.fmu: 'height' is not a signal"),
        ({**VARIABLES, "z": "altitud"}, None, "fmu_variables", r"ForeignPlant.fmu has no variable 'altitud'"),
        (
            {**VARIABLES, "z": "F_thrust", "thrust": "altitude"},
            None,
            "fmu_variables",
            r"variable 'F_thrust' \(mapped from pyco's z\) is a Real input, expected a Real output",
        ),
        (
            {**VARIABLES, "z": "mass"},
            None,
            "fmu_variables",
            r"variable 'mass' \(mapped from pyco's z\) is a Real parameter, expected a Real output",
        ),
        ({**VARIABLES, "az": "altitude"}, None, "fmu_variables", r"'altitude' is mapped from both z and az"),
        (
            {k: v for k, v in VARIABLES.items() if k != "vz"},
            None,
            "fmu_variables",
            r"ForeignPlant.fmu: no output for pyco's vz \(map one with fmu_variables",
        ),
        (
            {k: v for k, v in VARIABLES.items() if k != "thrust"},
            None,
            "fmu_variables",
            r"ForeignPlant.fmu: no input for pyco's thrust or vz_cmd",
        ),
        (None, {**PARAMETERS, "weight": "mass"}, "fmu_parameters", r"'weight' is not a parameter of pyco's plants"),
        (
            None,
            {**PARAMETERS, "m": "altitude"},
            "fmu_parameters",
            r"variable 'altitude' \(mapped from pyco's m\) is a Real output, expected a Real parameter",
        ),
        (None, {**PARAMETERS, "m": "masss"}, "fmu_parameters", r"ForeignPlant.fmu has no variable 'masss'"),
        (
            None,
            {k: v for k, v in PARAMETERS.items() if k != "m"},
            "parameters.m",
            r"ForeignPlant.fmu has no parameter 'm', expected one of g, ",
        ),
        (
            None,
            {k: v for k, v in PARAMETERS.items() if k != "g"},
            "fmu_parameters",
            r"ForeignPlant.fmu: no parameter for pyco's g \(map one with fmu_parameters",
        ),
    ],
)
def test_a_mapping_error_is_one_line_naming_the_fmu_and_the_variable(
    tmp_path, foreign_fmu, capsys, variables, parameters, key, message
):
    path = _mapped(tmp_path, foreign_fmu, variables, parameters)
    out = tmp_path / "out"
    rc, _, err = pyco_main("run", path, "--out", out, capsys=capsys)
    assert rc == 2 and one_error_line(err), err
    assert re.search(rf"\[plant\] {key}: .*{message}", err), err
    assert not out.exists()


def test_a_parameter_is_set_by_pycos_name_and_a_taken_fmu_name_is_refused(tmp_path, foreign_fmu):
    path = _mapped(tmp_path, foreign_fmu)
    plant = scenario.build(scenario.load(path, ["plant.parameters.z0=4.5"])).plant
    assert plant.parameter("z0") == 4.5
    with pytest.raises(
        ScenarioError, match=r"parameters.h0: ForeignPlant.fmu has no parameter 'h0', expected one of m, "
    ):
        scenario.load(path, ["plant.parameters.h0=4.5"])


def test_a_value_for_a_parameter_the_fmu_does_not_expose(tmp_path, foreign_fmu):
    """``g = 9.5`` where the FMU has no parameter g: pyco's parts use it (the efference copy's g);
    a value for a parameter the FMU has, or a [plant] parameters entry for it, is refused."""
    params = {k: v for k, v in PARAMETERS.items() if k != "g"} | {"g": 9.5}
    scn = scenario.load(_mapped(tmp_path, foreign_fmu, parameters=params))
    plant = scenario.build(scn).plant
    assert plant.parameter("g") == 9.5 and plant.has_parameter("g")
    with pytest.raises(ScenarioError, match=r"parameters.g: ForeignPlant.fmu does not expose g"):
        scenario.load(_mapped(tmp_path, foreign_fmu, parameters=params), ["plant.parameters.g=9.7"])
    shipped = tmp_path / "shipped.toml"
    shipped.write_text(
        scenario_path("fixed_gain_landing")
        .read_text()
        .replace('fmu = "VerticalQuadrotor"\n', 'fmu = "VerticalQuadrotor"\nfmu_parameters = { g = 9.81 }\n')
    )
    with pytest.raises(ScenarioError, match=r"VerticalQuadrotor.fmu: g = 9.81: the FMU has a parameter g"):
        scenario.load(shipped)


def test_the_fmi3_plant_under_an_explicit_mapping_runs_as_without_it(tmp_path):
    """FMI 3.0 (Float64 variables): the shipped FMI 3 plant mapped name for name runs bit for bit
    as unmapped (the mapping takes the variables it names, nothing else changes)."""
    fmu = fmu_path("VerticalQuadrotor", 3)
    identity = {"thrust": "thrust", "z": "z", "vz": "vz"}
    base = ["plant.fmi_version=3", "run.end_time=3.0"]
    plain = _run(scenario_path("fixed_gain_landing"), *base)
    mapped = _run(
        scenario_path("fixed_gain_landing"),
        *base,
        f"plant.fmu={fmu}",
        *[f'plant.fmu_variables.{k}="{v}"' for k, v in identity.items()],
        'plant.fmu_parameters.m="m"',
    )
    np.testing.assert_array_equal(plain["z"], mapped["z"])
    np.testing.assert_array_equal(plain["thrust"], mapped["thrust"])


def test_a_model_exchange_only_plant_is_refused_in_one_line(tmp_path, capsys):
    src = fmu_path("VerticalQuadrotor", 2)
    dst = tmp_path / "MeOnly.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data, n = re.subn(rb"<CoSimulation[^>]*?(/>|>.*?</CoSimulation>)", b"", data, flags=re.S)
                assert n == 1
            zout.writestr(item, data)
    rc, _, err = pyco_main(
        "run", scenario_path("fixed_gain_landing"), "--set", f"plant.fmu={dst}", "--out", tmp_path / "o", capsys=capsys
    )
    assert rc == 2 and one_error_line(err), err
    assert "plant.fmu: MeOnly.fmu: Model Exchange only, expected a Co-Simulation FMU" in err


def test_the_export_refuses_a_mapped_plant_in_one_line(tmp_path, foreign_fmu, capsys):
    """The SSD would name the plant's connectors by pyco's names, which the FMU does not have."""
    out = tmp_path / "ssp"
    rc, _, err = pyco_main("export", _mapped(tmp_path, foreign_fmu), "--out", out, capsys=capsys)
    assert rc == 2 and one_error_line(err), err
    assert "[plant] fmu_variables: pyco export does not map a plant FMU's names yet" in err
    assert not out.exists()
