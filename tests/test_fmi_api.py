"""The FMI API of the committed FMUs refuses bad arguments instead of crashing.

Every function the binaries export is called through ctypes with bad
arguments — a NULL instance, NULL output pointers and arrays, unknown value
references, an unknown ``fmuType``, out-of-domain parameters, FMU states of
another model or interface — in the state where the call is otherwise
allowed, so that the argument check itself is reached.  Each call must
return an error status and log a message through the importer's logger.
The calls run in a subprocess (this file, run as a script), so that a crash
fails the test instead of killing pytest.  The FMI 2 calls also count the
importer's allocateMemory/freeMemory calls.
"""

from __future__ import annotations

import ctypes as C
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

P, N, D, U, I, B = "p", "n", "d", "u", "i", "b"  # pointer, size_t, double, unsigned, int, bool
NAN = float("nan")

# --------------------------------------------------------------------------- call tables
# name: (state the instance is put in, argument types after the instance, bad arguments)
# states: I instantiated, E ME event mode, C ME continuous-time mode, S CS step mode
FMI2 = {
    "fmi2SetDebugLogging": ("I", [I, N, P], [1, 1, None]),
    "fmi2SetupExperiment": ("I", [I, D, D, I, D], [1, NAN, 0.0, 0, 0.0]),
    "fmi2EnterInitializationMode": ("S", [], []),
    "fmi2ExitInitializationMode": ("S", [], []),
    "fmi2Terminate": ("I", [], []),
    "fmi2GetReal": ("S", [P, N, P], [None, 1, None]),
    "fmi2GetInteger": ("S", [P, N, P], [None, 1, None]),
    "fmi2GetBoolean": ("S", [P, N, P], [None, 1, None]),
    "fmi2GetString": ("S", [P, N, P], [None, 1, None]),
    "fmi2SetReal": ("S", [P, N, P], [None, 1, None]),
    "fmi2SetInteger": ("S", [P, N, P], [None, 1, None]),
    "fmi2SetBoolean": ("S", [P, N, P], [None, 1, None]),
    "fmi2SetString": ("S", [P, N, P], [None, 1, None]),
    "fmi2GetFMUstate": ("S", [P], [None]),
    "fmi2SetFMUstate": ("S", [P], [None]),
    "fmi2FreeFMUstate": ("S", [P], [None]),
    "fmi2SerializedFMUstateSize": ("S", [P, P], [None, None]),
    "fmi2SerializeFMUstate": ("S", [P, P, N], [None, None, 8]),
    "fmi2DeSerializeFMUstate": ("S", [P, N, P], [None, 8, None]),
    "fmi2GetDirectionalDerivative": ("S", [P, N, P, N, P, P], [None, 1, None, 1, None, None]),
    "fmi2EnterEventMode": ("S", [], []),
    "fmi2NewDiscreteStates": ("E", [P], [None]),
    "fmi2EnterContinuousTimeMode": ("S", [], []),
    "fmi2CompletedIntegratorStep": ("C", [I, P, P], [1, None, None]),
    "fmi2SetTime": ("C", [D], [NAN]),
    "fmi2SetContinuousStates": ("C", [P, N], [None, 2]),
    "fmi2GetDerivatives": ("C", [P, N], [None, 2]),
    "fmi2GetEventIndicators": ("C", [P, N], [None, 1]),
    "fmi2GetContinuousStates": ("C", [P, N], [None, 2]),
    "fmi2GetNominalsOfContinuousStates": ("C", [P, N], [None, 2]),
    "fmi2SetRealInputDerivatives": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi2GetRealOutputDerivatives": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi2DoStep": ("S", [D, D, I], [0.0, NAN, 1]),
    "fmi2CancelStep": ("S", [], []),
    "fmi2GetStatus": ("S", [I, P], [0, None]),
    "fmi2GetRealStatus": ("S", [I, P], [2, None]),
    "fmi2GetIntegerStatus": ("S", [I, P], [0, None]),
    "fmi2GetBooleanStatus": ("S", [I, P], [3, None]),
    "fmi2GetStringStatus": ("S", [I, P], [1, None]),
}
# functions without an instance argument (checked separately) or that cannot be misused
FMI2_OTHER = {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate", "fmi2FreeInstance", "fmi2Reset"}

_GET3 = ("S", [P, N, P, N], [None, 1, None, 1])
_GET3_VALUES = ("S", [P, N, P, N], [None, 1, None, 1])
FMI3 = {
    "fmi3SetDebugLogging": ("I", [B, N, P], [1, 1, None]),
    "fmi3EnterInitializationMode": ("I", [B, D, D, B, D], [1, NAN, 0.0, 0, 0.0]),
    "fmi3ExitInitializationMode": ("S", [], []),
    "fmi3EnterEventMode": ("S", [], []),
    "fmi3Terminate": ("I", [], []),
    **{
        f"fmi3{k}{t}": _GET3
        for k in ("Get", "Set")
        for t in (
            "Float32",
            "Float64",
            "Int8",
            "UInt8",
            "Int16",
            "UInt16",
            "Int32",
            "UInt32",
            "Int64",
            "UInt64",
            "Boolean",
            "String",
        )
    },
    "fmi3GetBinary": ("S", [P, N, P, P, N], [None, 1, None, None, 1]),
    "fmi3SetBinary": ("S", [P, N, P, P, N], [None, 1, None, None, 1]),
    "fmi3GetClock": ("S", [P, N, P], [None, 1, None]),
    "fmi3SetClock": ("S", [P, N, P], [None, 1, None]),
    "fmi3GetNumberOfVariableDependencies": ("S", [U, P], [1, None]),
    "fmi3GetVariableDependencies": ("S", [U, P, P, P, P, N], [1, None, None, None, None, 1]),
    "fmi3GetFMUState": ("S", [P], [None]),
    "fmi3SetFMUState": ("S", [P], [None]),
    "fmi3FreeFMUState": ("S", [P], [None]),
    "fmi3SerializedFMUStateSize": ("S", [P, P], [None, None]),
    "fmi3SerializeFMUState": ("S", [P, P, N], [None, None, 8]),
    "fmi3DeserializeFMUState": ("S", [P, N, P], [None, 8, None]),
    "fmi3GetDirectionalDerivative": ("S", [P, N, P, N, P, N, P, N], [None, 1, None, 1, None, 1, None, 1]),
    "fmi3GetAdjointDerivative": ("S", [P, N, P, N, P, N, P, N], [None, 1, None, 1, None, 1, None, 1]),
    "fmi3EnterConfigurationMode": ("I", [], []),
    "fmi3ExitConfigurationMode": ("I", [], []),
    "fmi3GetIntervalDecimal": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi3GetIntervalFraction": ("S", [P, N, P, P, P], [None, 1, None, None, None]),
    "fmi3GetShiftDecimal": ("S", [P, N, P], [None, 1, None]),
    "fmi3GetShiftFraction": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi3SetIntervalDecimal": ("S", [P, N, P], [None, 1, None]),
    "fmi3SetIntervalFraction": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi3SetShiftDecimal": ("S", [P, N, P], [None, 1, None]),
    "fmi3SetShiftFraction": ("S", [P, N, P, P], [None, 1, None, None]),
    "fmi3EvaluateDiscreteStates": ("I", [], []),
    "fmi3UpdateDiscreteStates": ("E", [P, P, P, P, P, P], [None] * 6),
    "fmi3EnterContinuousTimeMode": ("S", [], []),
    "fmi3CompletedIntegratorStep": ("C", [B, P, P], [1, None, None]),
    "fmi3SetTime": ("C", [D], [NAN]),
    "fmi3SetContinuousStates": ("C", [P, N], [None, 2]),
    "fmi3GetContinuousStateDerivatives": ("C", [P, N], [None, 2]),
    "fmi3GetEventIndicators": ("C", [P, N], [None, 1]),
    "fmi3GetContinuousStates": ("C", [P, N], [None, 2]),
    "fmi3GetNominalsOfContinuousStates": ("C", [P, N], [None, 2]),
    "fmi3GetNumberOfEventIndicators": ("C", [P], [None]),
    "fmi3GetNumberOfContinuousStates": ("C", [P], [None]),
    "fmi3EnterStepMode": ("I", [], []),
    "fmi3GetOutputDerivatives": ("S", [P, N, P, P, N], [None, 1, None, None, 1]),
    "fmi3DoStep": ("S", [D, D, B, P, P, P, P], [0.0, 0.01, 1, None, None, None, None]),
    "fmi3ActivateModelPartition": ("S", [U, D], [0, 0.0]),
}
FMI3_OTHER = {
    "fmi3GetVersion",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3Reset",
}

_CTYPE = {P: C.c_void_p, N: C.c_size_t, D: C.c_double, U: C.c_uint, I: C.c_int, B: C.c_bool}


# --------------------------------------------------------------------------- harness
class Harness:
    """ctypes access to one FMU binary, with a logger and counted memory callbacks."""

    def __init__(self, unzipdir: Path):
        from fmpy import read_model_description

        self.md = read_model_description(str(unzipdir))
        self.version = int(self.md.fmiVersion[0])
        self.name = self.md.coSimulation.modelIdentifier
        platform = "linux64" if self.version == 2 else "x86_64-linux"
        self.lib = C.CDLL(str(unzipdir / "binaries" / platform / f"{self.name}.so"))
        self.token = (self.md.guid if self.version == 2 else self.md.instantiationToken).encode()
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.live: dict[int, int] = {}
        self.allocations = 0
        self.frees = 0
        self._keep = []
        if self.version == 2:
            self._callbacks = self._fmi2_callbacks()
        else:
            self._log3 = C.CFUNCTYPE(None, C.c_void_p, C.c_int, C.c_char_p, C.c_char_p)(
                lambda env, status, category, message: self.messages.append((status, message.decode()))
            )

    def _fmi2_callbacks(self):
        logger_t = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
        alloc_t = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
        free_t = C.CFUNCTYPE(None, C.c_void_p)
        libc = C.CDLL(None)
        libc.calloc.restype = C.c_void_p
        libc.calloc.argtypes = [C.c_size_t, C.c_size_t]
        libc.free.argtypes = [C.c_void_p]

        def allocate(n, size):
            p = libc.calloc(n, size)
            self.allocations += 1
            self.live[p] = n * size
            return p

        def release(p):
            if p is None:
                return
            self.frees += 1
            self.live.pop(p, None)
            libc.free(p)

        class Callbacks(C.Structure):
            _fields_ = [
                ("logger", logger_t),
                ("allocateMemory", alloc_t),
                ("freeMemory", free_t),
                ("stepFinished", C.c_void_p),
                ("componentEnvironment", C.c_void_p),
            ]

        cb = Callbacks(
            logger_t(lambda env, name, status, category, message: self.messages.append((status, message.decode()))),
            alloc_t(allocate),
            free_t(release),
            None,
            None,
        )
        return cb

    def fn(self, name, argtypes, restype=C.c_int):
        f = getattr(self.lib, name)
        f.argtypes = argtypes
        f.restype = restype
        return f

    def instantiate(self, kind="CS", name=b"plant", fmu_type=None, token=None, **kw):
        token = self.token if token is None else token
        if self.version == 2:
            f = self.fn(
                "fmi2Instantiate",
                [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_void_p, C.c_int, C.c_int],
                C.c_void_p,
            )
            fmu_type = (1 if kind == "CS" else 0) if fmu_type is None else fmu_type
            return f(name, fmu_type, token, b"", C.cast(C.pointer(self._callbacks), C.c_void_p), 0, 0)
        if kind == "ME":
            f = self.fn(
                "fmi3InstantiateModelExchange",
                [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, C.c_void_p, C.c_void_p],
                C.c_void_p,
            )
            return f(name, token, None, False, False, None, C.cast(self._log3, C.c_void_p))
        f = self.fn(
            "fmi3InstantiateCoSimulation",
            [
                C.c_char_p,
                C.c_char_p,
                C.c_char_p,
                C.c_bool,
                C.c_bool,
                C.c_bool,
                C.c_bool,
                C.c_void_p,
                C.c_size_t,
                C.c_void_p,
                C.c_void_p,
                C.c_void_p,
            ],
            C.c_void_p,
        )
        vrs = kw.get("intermediate", [])
        array = (C.c_uint * max(1, len(vrs)))(*vrs)
        return f(
            name,
            token,
            None,
            False,
            False,
            False,
            False,
            C.cast(array, C.c_void_p) if vrs else None,
            len(vrs),
            None,
            C.cast(self._log3, C.c_void_p),
            None,
        )

    def free(self, c):
        self.fn(f"fmi{self.version}FreeInstance", [C.c_void_p], None)(c)

    def call(self, name, *args):
        types = [_CTYPE[a[0]] for a in args]
        return self.fn(name, types)(*[a[1] for a in args])

    def set_real(self, c, name, value):
        vr = (C.c_uint * 1)(self.vr[name])
        val = (C.c_double * 1)(value)
        if self.version == 2:
            return self.call("fmi2SetReal", (P, c), (P, C.cast(vr, C.c_void_p)), (N, 1), (P, C.cast(val, C.c_void_p)))
        return self.call(
            "fmi3SetFloat64", (P, c), (P, C.cast(vr, C.c_void_p)), (N, 1), (P, C.cast(val, C.c_void_p)), (N, 1)
        )

    def in_state(self, state):
        """A new instance in ``state`` (I, E, C or S); asserts every call on the way."""
        c = self.instantiate("CS" if state in "IS" else "ME")
        assert c, self.messages
        if state == "I":
            return c
        v = self.version
        if v == 2:
            assert self.call("fmi2SetupExperiment", (P, c), (I, 0), (D, 0.0), (D, 0.0), (I, 0), (D, 0.0)) == 0
            assert self.call("fmi2EnterInitializationMode", (P, c)) == 0
        else:
            assert self.call("fmi3EnterInitializationMode", (P, c), (B, 0), (D, 0.0), (D, 0.0), (B, 0), (D, 0.0)) == 0
        assert self.call(f"fmi{v}ExitInitializationMode", (P, c)) == 0, self.messages
        if state == "C":
            assert self.call(f"fmi{v}EnterContinuousTimeMode", (P, c)) == 0
        return c


def _bad_calls(h: Harness) -> dict:
    """Run every call of the table with bad arguments; return what happened."""
    table, other = (FMI2, FMI2_OTHER) if h.version == 2 else (FMI3, FMI3_OTHER)
    results = {}
    for name, (state, types, bad) in table.items():
        # 1. a NULL instance: an error status (nothing to log with)
        null_status = h.call(name, (P, None), *zip(types, bad, strict=True))
        # 2. bad arguments on an instance in the state where the call is otherwise allowed
        c = h.in_state(state)
        before = len(h.messages)
        status = h.call(name, (P, c), *zip(types, bad, strict=True))
        logged = [m for s, m in h.messages[before:] if s >= 3]
        h.free(c)
        results[name] = {"null": null_status, "status": status, "logged": logged}
    results["_other"] = sorted(other)
    return results


def _specific(h: Harness) -> dict:
    """Named checks: value reference 0, fmuType, instance name, domains, foreign states."""
    v = h.version
    out = {}

    def errors_since(n):
        return [m for s, m in h.messages[n:] if s >= 3]

    c = h.in_state("S")
    buf = (C.c_double * 1)()
    vr0 = (C.c_uint * 1)(0)
    n = len(h.messages)
    if v == 2:
        st = h.call("fmi2GetReal", (P, c), (P, C.cast(vr0, C.c_void_p)), (N, 1), (P, C.cast(buf, C.c_void_p)))
    else:
        bad_vr = (C.c_uint * 1)(9999)
        st = h.call(
            "fmi3GetFloat64", (P, c), (P, C.cast(bad_vr, C.c_void_p)), (N, 1), (P, C.cast(buf, C.c_void_p)), (N, 1)
        )
    out["unknown_vr"] = [st, errors_since(n)]
    # time (value reference 0) is declared in FMI 3 only
    if v == 3:
        st = h.call(
            "fmi3GetFloat64", (P, c), (P, C.cast(vr0, C.c_void_p)), (N, 1), (P, C.cast(buf, C.c_void_p)), (N, 1)
        )
        out["time_vr0_fmi3"] = [st, buf[0]]
    h.free(c)

    n = len(h.messages)
    out["null_name"] = [h.instantiate(name=None) is None, errors_since(n)]
    n = len(h.messages)
    out["empty_name"] = [h.instantiate(name=b"") is None, errors_since(n)]
    if v == 2:
        n = len(h.messages)
        out["fmu_type_42"] = [h.instantiate(fmu_type=42) is None, errors_since(n)]
    else:
        n = len(h.messages)
        c = h.instantiate(intermediate=[h.vr["z"], h.vr["vz"]])
        out["intermediate"] = [c is None, errors_since(n)]
    n = len(h.messages)
    out["wrong_token"] = [h.instantiate(token=b"{nope}") is None, errors_since(n)]

    # out-of-domain parameters: refused when set (m = 0 too, an excluded minimum)
    c = h.in_state("I")
    for name, value in (("m", 0.0), ("m", -1.0), ("rho", -0.1), ("C_D", -1.0), ("A", -2.0)):
        n = len(h.messages)
        out[f"domain_{name}_{value}"] = [h.set_real(c, name, value), errors_since(n)]
    out["domain_rho_0"] = [h.set_real(c, "rho", 0.0), errors_since(len(h.messages))]
    h.free(c)
    return out


def _states(h: Harness, other: Harness) -> dict:
    """FMU states of another model and of the other interface are refused with a message."""
    v = h.version
    out = {}
    get = f"fmi{v}GetFMUstate" if v == 2 else "fmi3GetFMUState"
    set_ = f"fmi{v}SetFMUstate" if v == 2 else "fmi3SetFMUState"
    free = f"fmi{v}FreeFMUstate" if v == 2 else "fmi3FreeFMUState"
    size_fn = "fmi2SerializedFMUstateSize" if v == 2 else "fmi3SerializedFMUStateSize"
    ser = "fmi2SerializeFMUstate" if v == 2 else "fmi3SerializeFMUState"
    deser = "fmi2DeSerializeFMUstate" if v == 2 else "fmi3DeserializeFMUState"

    def saved(harness, state):
        c = harness.in_state(state)
        s = C.c_void_p()
        assert harness.call(get, (P, c), (P, C.cast(C.pointer(s), C.c_void_p))) == 0
        size = C.c_size_t()
        assert harness.call(size_fn, (P, c), (P, s), (P, C.cast(C.pointer(size), C.c_void_p))) == 0
        raw = (C.c_char * size.value)()
        assert harness.call(ser, (P, c), (P, s), (P, C.cast(raw, C.c_void_p)), (N, size.value)) == 0
        return c, s, bytes(raw)

    mine_cs, state_cs, raw_cs = saved(h, "S")
    mine_me, state_me, raw_me = saved(h, "E")
    theirs, state_other, raw_other = saved(other, "S")
    for label, c, s in (
        ("other_model", mine_cs, state_other),
        ("cs_in_me", mine_me, state_cs),
        ("own", mine_cs, state_cs),
    ):
        n = len(h.messages)
        out[f"set_{label}"] = [h.call(set_, (P, c), (P, s)), [m for st, m in h.messages[n:] if st >= 3]]
    for label, c, raw in (
        ("other_model", mine_cs, raw_other),
        ("cs_in_me", mine_me, raw_cs),
        ("truncated", mine_cs, raw_cs[:20]),
        ("own", mine_cs, raw_cs),
    ):
        n = len(h.messages)
        s = C.c_void_p()
        buf = C.create_string_buffer(raw, len(raw))
        st = h.call(deser, (P, c), (P, C.cast(buf, C.c_void_p)), (N, len(raw)), (P, C.cast(C.pointer(s), C.c_void_p)))
        out[f"deserialize_{label}"] = [st, [m for x, m in h.messages[n:] if x >= 3]]
        if st == 0:
            h.call(free, (P, c), (P, C.cast(C.pointer(s), C.c_void_p)))
    for harness, c, s in ((h, mine_cs, state_cs), (h, mine_me, state_me), (other, theirs, state_other)):
        assert harness.call(free, (P, c), (P, C.cast(C.pointer(s), C.c_void_p))) == 0
        harness.free(c)
    return out


def harness_main(fmu: str, other_fmu: str) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        dirs = []
        for k, path in enumerate((fmu, other_fmu)):
            d = Path(tmp) / str(k)
            with zipfile.ZipFile(path) as zf:
                zf.extractall(d)
            dirs.append(d)
        h, other = Harness(dirs[0]), Harness(dirs[1])
        result = {
            "bad": _bad_calls(h),
            "specific": _specific(h),
            "states": _states(h, other),
            "exported": exported_functions(dirs[0]),
            "memory": [h.allocations, h.frees, len(h.live)],
        }
    print(json.dumps(result))


def exported_functions(unzipdir: Path) -> list[str]:
    so = next((unzipdir / "binaries").rglob("*.so"))
    out = subprocess.run(
        ["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True
    ).stdout.split()
    return sorted(out[2::3])


# --------------------------------------------------------------------------- tests
REPO = Path(__file__).resolve().parent.parent


_reports: dict[int, dict] = {}


def _run_harness(v: int) -> dict:
    if v not in _reports:
        fmu = REPO / "fmus" / f"fmi{v}" / "VerticalQuadrotor.fmu"
        other = REPO / "fmus" / f"fmi{v}" / "PlanarQuadrotor.fmu"
        proc = subprocess.run(
            [sys.executable, __file__, str(fmu), str(other)], capture_output=True, text=True, timeout=300
        )
        assert proc.returncode == 0, f"the harness crashed ({proc.returncode}): {proc.stderr[-2000:]}"
        _reports[v] = json.loads(proc.stdout)
    return _reports[v]


@pytest.fixture(params=[2, 3])
def report(request):
    return request.param, _run_harness(request.param)


def test_every_exported_function_is_called(report):
    v, r = report
    covered = set(FMI2 if v == 2 else FMI3) | set(FMI2_OTHER if v == 2 else FMI3_OTHER)
    assert set(r["exported"]) == covered


def test_bad_arguments_give_an_error_and_a_message(report):
    v, r = report
    failures = []
    for name, res in r["bad"].items():
        if name == "_other":
            continue
        if res["null"] != 3:
            failures.append(f"{name}(NULL instance) returned {res['null']}")
        if res["status"] != 3:
            failures.append(f"{name}(bad arguments) returned {res['status']}")
        elif not res["logged"] or not any(name in m for m in res["logged"]):
            failures.append(f"{name}: no message naming it was logged: {res['logged']}")
    assert not failures, "\n".join(failures)


def test_named_refusals(report):
    v, r = report
    s = r["specific"]
    assert s["unknown_vr"][0] == 3
    assert "unknown value reference" in s["unknown_vr"][1][0]
    if v == 3:
        assert s["time_vr0_fmi3"] == [0, 0.0]  # time is declared in FMI 3
    for key in ("null_name", "empty_name", "wrong_token"):
        refused, messages = s[key]
        assert refused and messages, key
    assert "instance name" in s["null_name"][1][0]
    if v == 2:
        assert s["fmu_type_42"][0] and "unknown fmuType 42" in s["fmu_type_42"][1][0]
    else:
        refused, messages = s["intermediate"]
        assert refused
        assert "z (value reference" in messages[0] and "vz (value reference" in messages[0]
        assert "event mode" not in messages[0]
    for key in ("domain_m_0.0", "domain_m_-1.0", "domain_rho_-0.1", "domain_C_D_-1.0", "domain_A_-2.0"):
        status, messages = s[key]
        assert status == 3 and "out of its domain" in messages[0], (key, messages)
    # the bound is the Modelica model's min of m (modelica/QuadrotorOF/VerticalQuadrotor.mo), read from the FMU
    from pyco.fmu import read_description
    from pyco.paths import fmu_path

    variables = read_description(fmu_path("VerticalQuadrotor", v)).modelVariables
    m_min = next(float(x.min) for x in variables if x.name == "m")
    assert m_min > 0
    assert f"m = 0 is out of its domain: it must be >= {m_min:g}" in s["domain_m_0.0"][1][0]
    assert s["domain_rho_0"][0] == 0  # a vacuum is allowed


def test_fmu_states_of_another_model_or_interface_are_refused(report):
    v, r = report
    st = r["states"]
    assert st["set_own"][0] == 0 and st["deserialize_own"][0] == 0
    for key in ("set_other_model", "deserialize_other_model"):
        assert st[key][0] == 3 and "belongs to another model" in st[key][1][0], st[key]
    for key in ("set_cs_in_me", "deserialize_cs_in_me"):
        assert st[key][0] == 3, st[key]
        assert "saved by a Co-Simulation instance" in st[key][1][0], st[key]
    assert st["deserialize_truncated"][0] == 3 and st["deserialize_truncated"][1]


def test_fmi2_memory_goes_through_the_importers_callbacks():
    """Every instance, name and FMU state of the FMI 2 harness run came from allocateMemory
    and went back through freeMemory (FMI 3 has no memory callbacks)."""
    allocations, frees, live = _run_harness(2)["memory"]
    assert allocations > 0
    assert allocations == frees and live == 0


if __name__ == "__main__":
    harness_main(sys.argv[1], sys.argv[2])
