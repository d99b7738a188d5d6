"""The analysis package's building blocks against references computed here: the ZOH
discretization (scipy) against the paper's closed form and a matrix exponential
summed in this file, the Pade state space (scipy's tf2ss) against its polynomials
and exp(-s tau), the scipy gain searches, the root-locus plots, and the package's
habits (library modules print nothing, docstring examples run)."""

import ast
import doctest
import importlib
import math
import pathlib

import numpy as np
import pytest
from numpy.testing import assert_allclose

import pyco.analysis as an
from pyco.analysis import (
    LinearPlant,
    continuous_loop,
    discrete_loop,
    discretize_zoh,
    first_instability,
    pade,
    pade_state_space,
    root_locus_map,
)
from pyco.errors import PycoError

PACKAGE = pathlib.Path(an.__file__).parent


def vertical(z, vz, p=0.0):
    return LinearPlant(A=[[0, 1], [0, -p]], B=[[0], [1]], C=[[-vz / z**2, 1 / z]], D=[[0]], state_names=("z", "vz"))


def expm_series(M, terms=60):
    """exp(M) by scaling and squaring of a plain Taylor sum (independent of scipy)."""
    M = np.asarray(M, float)
    s = max(0, math.ceil(math.log2(max(np.linalg.norm(M, 1), 1e-300))) + 1)
    X = M / 2**s
    E, term = np.eye(len(M)), np.eye(len(M))
    for k in range(1, terms):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def zoh_by_quadrature(A, B, T, n=4000):
    """Gamma = int_0^T exp(A t) dt B by composite Simpson on exp(A t) (series above)."""
    t = np.linspace(0.0, T, n + 1)
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    G = sum(wi * expm_series(np.asarray(A) * ti) for wi, ti in zip(w, t, strict=True)) * (T / (3 * n))
    return expm_series(np.asarray(A) * T), G @ np.asarray(B, float)


# ---------------------------------------------------------------------- ZOH (scipy)


@pytest.mark.parametrize("p", [0.0, 1e-6, 0.2, 3.0])
@pytest.mark.parametrize("T", [0.001, 0.03, 0.5])
def test_zoh_matches_paper_closed_form(p, T):
    Phi, Gamma = discretize_zoh([[0, 1], [0, -p]], [[0], [1]], T)
    if p == 0:  # the paper's vacuum matrices
        ref_phi, ref_gamma = [[1, T], [0, 1]], [T**2 / 2, T]
    else:  # the paper's drag matrices, with expm1 for small pT
        e = -math.expm1(-p * T)  # 1 - e^{-pT}
        x = p * T
        if x < 0.1:  # T/p - (1-e^{-pT})/p^2 cancels: its series T^2 sum (-x)^k/(k+2)!
            g0 = T**2 * sum((-x) ** k / math.factorial(k + 2) for k in range(12))
        else:
            g0 = T / p - e / p**2
        ref_phi = [[1, e / p], [0, 1 - e]]
        ref_gamma = [g0, e / p]
    assert_allclose(Phi, ref_phi, rtol=1e-12, atol=1e-15)
    assert_allclose(Gamma.ravel(), ref_gamma, rtol=1e-10)


def test_zoh_matches_independent_matrix_exponential():
    # a planar-like plant with coupled, non-normal dynamics and two inputs
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-0.3, -0.7, 0.2, 0.0], [0.0, 0.0, 0.0, 1.0], [0.1, 0.0, -2.0, -0.4]])
    B = np.array([[0.0, 0.0], [1.0, 0.2], [0.0, 0.0], [0.0, 1.0]])
    for T in (0.01, 0.03, 0.2):
        Phi, Gamma = discretize_zoh(A, B, T)
        ref_phi, ref_gamma = zoh_by_quadrature(A, B, T, n=400)
        assert_allclose(Phi, ref_phi, rtol=1e-12, atol=1e-14)
        assert_allclose(Gamma, ref_gamma, rtol=1e-9, atol=1e-13)
        # and the augmented-matrix identity, evaluated with the series
        aug = np.zeros((6, 6))
        aug[:4, :4], aug[:4, 4:] = A, B
        E = expm_series(aug * T)
        assert_allclose(Gamma, E[:4, 4:], rtol=1e-11, atol=1e-15)


def test_zoh_rejects_bad_period():
    with pytest.raises(PycoError, match="period: expected a positive number, got 0"):
        discretize_zoh([[0]], [[1]], 0)


# ------------------------------------------------------------- Pade state space


@pytest.mark.parametrize("order", [1, 2, 3, 6])
@pytest.mark.parametrize("tau", [0.03, 0.15, 1.0])
def test_pade_state_space_is_the_pade_transfer_function(order, tau):
    A, B, C, D = pade_state_space(tau, order)
    num, den = pade(tau, order)
    assert A.shape == (order, order)
    for s in (0.3j / tau, 1.0 / tau, (2 + 5j) / tau, -0.5 / tau + 3j / tau):
        g = (C @ np.linalg.solve(s * np.eye(order) - A, B))[0, 0] + D
        assert_allclose(g, np.polyval(num, s) / np.polyval(den, s), rtol=1e-10)
    # all-pass, and the delay's phase at low frequency (error ~ (w tau)^(2n+1))
    w = 0.05 / tau
    g = (C @ np.linalg.solve(1j * w * np.eye(order) - A, B))[0, 0] + D
    assert_allclose(abs(g), 1.0, rtol=1e-10)
    assert_allclose(g, np.exp(-1j * w * tau), atol=0.05 ** (2 * order + 1) + 1e-12)
    # balanced: the entries no longer span the decades of tau^-k
    big = np.abs(A[A != 0])
    assert big.max() / big.min() < 1e3


def test_pade_rejects_bad_order():
    with pytest.raises(PycoError, match="pade order: expected a positive integer"):
        pade(0.1, 0)
    with pytest.raises(PycoError, match="pade order: expected a positive integer"):
        pade(0.1, 1.5)


# ------------------------------------------------------------------- gain searches


def test_first_instability_solves_the_margin_to_machine_precision():
    # hover, vacuum, one sample of delay: w (w - 1) + K T / z = 0 has |w| = 1 at K = z/T
    z, T = 10.0, 0.03
    loop = discrete_loop(vertical(z, 0.0), T, delay_samples=1)
    k = first_instability(loop, 1e-3, 1e9)
    assert_allclose(k, z / T, rtol=1e-12)
    assert loop.is_stable(k * (1 - 1e-9)) and not loop.is_stable(k * (1 + 1e-9))


def test_first_instability_none_below_k_max():
    loop = continuous_loop(vertical(10.0, -0.1, 0.1), 0.0)  # stable for every gain
    assert first_instability(loop, 1e-3, 1e4) is None


def test_onset_is_a_maximum_of_the_real_axis_gain():
    # the onset gain is the largest K(sigma) = -1/L(sigma) on the breakaway segment
    z, vz = 10.0, -0.1
    r = an.continuous_gains(z, 0.15, 2, drag=0.5, theta_ref=-0.01, plant=vertical(z, vz, 0.1))
    s0 = r.onset_pole
    grid = np.linspace(s0 - 0.5, s0 + 0.5, 2001)
    k = np.array([r.loop.gain_at(s).real for s in grid])
    assert_allclose(r.onset_gain, k.max(), rtol=1e-9)
    assert abs(grid[np.argmax(k)] - s0) < 1e-3


# ----------------------------------------------------------------- root-locus plots


def _loci(domain):
    if domain == "discrete":
        results = [an.critical_gain_discrete(z, 0.03, vz=-0.01 * z, plant=vertical(z, -0.01 * z)) for z in (1.0, 10.0)]
        return an.discrete_root_loci(results)[0.03]
    results = [
        an.continuous_gains(z, 0.15, 2, drag=0.5, theta_ref=-0.01, plant=vertical(z, -0.01 * z, 0.01 * z))
        for z in (1.0, 10.0)
    ]
    return an.continuous_root_loci(results)[0.15]


@pytest.mark.parametrize("domain, plane", [("discrete", "z-plane"), ("continuous", "s-plane")])
def test_root_locus_axes_name_the_plane(domain, plane):
    fig = an.plot_root_locus(_loci(domain), title="t")
    ax = fig.axes[0]
    assert plane in ax.get_xlabel() and plane in ax.get_ylabel()
    if domain == "discrete":
        assert "Re(w)" in ax.get_xlabel() and "Z-transform" in ax.get_xlabel()
    else:
        assert ax.get_xlabel() == "Re(s), s-plane [1/s]"
        assert ax.get_ylabel() == "Im(s), s-plane [rad/s]"


@pytest.mark.parametrize("domain", ["discrete", "continuous"])
def test_root_locus_keeps_every_curve_visible(domain):
    loci = _loci(domain)
    # the two heights give the same curve in the plane (the paper's "equal in shape"):
    # the least stable pole at the end of the sweep
    ends = [lc.poles[-1][np.argmax(np.abs(lc.poles[-1]) if domain == "discrete" else lc.poles[-1].real)] for lc in loci]
    assert_allclose(ends[0], ends[1], rtol=0.05)
    ax = an.plot_root_locus(loci).axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    first, last = lines["z = 1 m"], lines["z = 10 m"]
    # the earlier curve lies under the later one and shows around it
    assert first.get_zorder() < last.get_zorder()
    assert first.get_linewidth() > last.get_linewidth() + 1.5
    assert first.get_linestyle() != last.get_linestyle()
    assert first.get_alpha() < 1.0 and last.get_alpha() in (None, 1.0)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "z = 1 m" in labels and "z = 10 m" in labels and "open-loop pole (K = 0)" in labels


def test_root_locus_plot_method(tmp_path):
    loop = discrete_loop(vertical(10.0, -0.1), 0.03)
    rl = root_locus_map(loop, np.geomspace(1e-2, 1e3, 50), label="z = 10 m", markers={"unstable": 666.0})
    assert rl.plane == "w"
    fig = rl.plot(title="one locus")
    assert fig.axes[0].get_title() == "one locus"
    fig.savefig(tmp_path / "rl.png")
    assert (tmp_path / "rl.png").stat().st_size > 1000


def test_plot_rejects_mixed_domains():
    d = root_locus_map(discrete_loop(vertical(10.0, -0.1), 0.03), [0.0, 1.0])
    c = root_locus_map(continuous_loop(vertical(10.0, -0.1), 0.15), [0.0, 1.0])
    with pytest.raises(ValueError, match="loci of one domain"):
        an.plot_root_locus([d, c])


def test_write_root_locus_plots(tmp_path):
    z = 10.0
    d = [an.critical_gain_discrete(z, T, vz=-0.1, plant=vertical(z, -0.1)) for T in (0.01, 0.03)]
    c = [an.continuous_gains(z, 0.15, 2, theta_ref=-0.01, plant=vertical(z, -0.1, 0.1))]
    paths = an.write_root_locus_plots(tmp_path / "sub", "z", d, c)
    assert [pathlib.Path(p).name for p in paths] == [
        "root_locus_discrete_z_T0.01.png",
        "root_locus_discrete_z_T0.03.png",
        "root_locus_continuous_z_tau0.15.png",
    ]
    assert all(pathlib.Path(p).stat().st_size > 1000 for p in paths)


# --------------------------------------------------------------------- the package


def _modules():
    return sorted(p for p in PACKAGE.glob("*.py"))


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.name)
def test_library_modules_print_nothing_and_import_no_cli(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            assert node.func.id != "print", f"{path.name}:{node.lineno}: print()"
        if isinstance(node, ast.Attribute) and node.attr in ("stdout", "stderr"):
            pytest.fail(f"{path.name}:{node.lineno}: sys.{node.attr}")
        if isinstance(node, ast.ImportFrom) and node.module:
            assert "cli" not in node.module.split(".") and "command" not in node.module, (
                f"{path.name}:{node.lineno}: imports {node.module}"
            )


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.name)
def test_docstring_examples_run(path):
    name = "pyco.analysis" if path.stem == "__init__" else f"pyco.analysis.{path.stem}"
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0


def test_public_api_is_documented():
    for name in an.__all__:
        obj = getattr(an, name)
        if callable(obj):
            assert obj.__doc__ and obj.__doc__.strip(), name
