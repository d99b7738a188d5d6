"""``pyco stability``: the command handler over :mod:`pyco.analysis` (parsing the
comma-separated options, printing the table or JSON, writing the root-locus plots).

A temporary home: it moves to ``pyco/cli/stability.py`` with the CLI package.
"""

from __future__ import annotations

import json
import math
import sys

from ..errors import PycoError

__all__ = ["cmd_stability"]


def _number_list(flag, text, allow_zero=False):
    kind = "non-negative" if allow_zero else "positive"
    msg = f"{flag}: expected comma-separated {kind} numbers, got {text!r}"
    items = [t.strip() for t in str(text).split(",")]
    if not items or any(not t for t in items):
        raise PycoError(msg)
    out = []
    for t in items:
        try:
            v = float(t)
        except ValueError:
            raise PycoError(msg) from None
        if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
            raise PycoError(msg)
        out.append(v)
    return out


def _fmt(v, spec=".6g"):
    if v is None:
        width = "".join(ch for ch in spec.split(".")[0] if ch.isdigit())
        return "-".rjust(int(width) if width else 1)
    return format(v, spec)


def cmd_stability(args) -> int:
    """``pyco stability``: critical gains of the sampled and delayed loop (the one the runs fly),
    of the ZOH loop and of the continuous loop with delay, as tables (or JSON) and root-locus plots."""
    zs = _number_list("--z", args.z)
    periods = _number_list("--period", args.period)
    delays = _number_list("--delay", args.delay, allow_zero=True)
    drag = float(args.drag)
    if not (math.isfinite(drag) and drag >= 0):
        raise PycoError(f"--drag: expected a non-negative number, got {args.drag!r}")
    theta_ref = float(args.theta_ref)
    if not math.isfinite(theta_ref):
        raise PycoError(f"--theta-ref: expected a number, got {args.theta_ref!r}")
    order = int(args.pade_order)
    if not 1 <= order <= 10:
        raise PycoError(f"--pade-order: expected an integer from 1 to 10, got {args.pade_order!r}")
    from .. import analysis  # lazy: a usage error is reported at once

    axis = args.axis
    fmu = analysis.default_fmu(axis)
    if not fmu.is_file():
        raise PycoError(f"plant FMU not found: {fmu} (build it with `pyco build`)")

    discrete, continuous, flown = [], [], []
    for z in zs:
        v = theta_ref * z
        plant = analysis.plant_at(z, v, drag, 0.0, axis, fmu)
        by_delay = {}
        for tau in delays:
            by_delay[tau] = analysis.continuous_gains(
                z, tau, order, drag=drag, theta_ref=theta_ref, axis=axis, plant=plant
            )
            continuous.append(by_delay[tau])
        for T in periods:
            zoh = analysis.critical_gain_discrete(
                z, T, vz=v if axis == "z" else 0.0, vx=v if axis == "x" else 0.0, drag=drag, axis=axis, plant=plant
            )
            discrete.append(zoh)
            for tau in delays:  # the loop the runs fly: sampled at T and delayed by tau
                d = round(tau / T)
                whole = abs(d * T - tau) <= 1e-9 * max(T, tau)
                both = (
                    analysis.critical_gain_discrete(
                        z,
                        T,
                        vz=v if axis == "z" else 0.0,
                        vx=v if axis == "x" else 0.0,
                        drag=drag,
                        axis=axis,
                        plant=plant,
                        delay_samples=d,
                    ).critical_gain
                    if whole
                    else None
                )
                flown.append(
                    {
                        "z": z,
                        "period": T,
                        "delay": tau,
                        "delay_samples": d if whole else None,
                        "critical_gain_sampled_delayed": both,
                        "critical_gain_zoh_only": zoh.critical_gain,
                        "instability_gain_continuous_delayed": by_delay[tau].instability_gain,
                    }
                )
    written = analysis.write_root_locus_plots(args.out, axis, discrete, continuous) if args.out else []

    if args.json:
        print(
            json.dumps(
                {
                    "axis": axis,
                    "theta_ref": theta_ref,
                    "sampled_delayed": flown,
                    "discrete": [r.as_dict() for r in discrete],
                    "continuous": [r.as_dict() for r in continuous],
                }
            )
        )
        return 0
    w = sys.stdout.write
    vname = "vz" if axis == "z" else "vx"
    w(
        f"Critical gain of the loop the runs fly: sampled (ZOH at T) and delayed by a whole number of "
        f"periods (axis {axis}), beside the ZOH-only and the continuous delayed loop\n"
    )
    w(
        f"{'z [m]':>8} {'T [s]':>7} {'delay [s]':>9} {'samples':>7} {'K sampled+delay':>15} "
        f"{'K ZOH only':>12} {'K continuous':>12}\n"
    )
    for f in flown:
        w(
            f"{f['z']:8.4g} {f['period']:7.4g} {f['delay']:9.4g} {_fmt(f['delay_samples'], '7d')} "
            f"{_fmt(f['critical_gain_sampled_delayed'], '15.6g')} {_fmt(f['critical_gain_zoh_only'], '12.6g')} "
            f"{_fmt(f['instability_gain_continuous_delayed'], '12.6g')}\n"
        )
    if any(f["delay_samples"] is None for f in flown):
        w("  - : the delay is not a whole number of periods (the master delays by whole samples)\n")
    w("\n")
    w(
        f"ZOH-discretized loop (axis {axis}, drag {drag:g} 1/m, theta_ref {theta_ref:g} 1/s, "
        f"plant linearized from {fmu.name})\n"
    )
    w(
        f"{'z [m]':>8} {'T [s]':>7} {vname + ' [m/s]':>10} {'p [1/s]':>9} {'K analytic':>12} "
        f"{'K numeric':>12} {'rel. diff':>10} {'2z/T':>10}\n"
    )
    for r in discrete:
        rd = r.relative_difference
        w(
            f"{r.z:8.4g} {r.period:7.4g} {r.vz if axis == 'z' else r.vx:10.4g} {r.p:9.4g} "
            f"{_fmt(r.analytic_gain, '12.6g')} {_fmt(r.critical_gain, '12.6g')} "
            f"{_fmt(rd, '10.2e')} {2 * r.z / r.period:10.6g}\n"
        )
    if any(r.critical_gain == 0 for r in discrete) or any(r.instability_gain == 0 for r in continuous):
        w("  0 : unstable at every gain > 0 (climbing operating point: the height drifts)\n")
    w(f"\nContinuous loop with delay (Pade order {order})\n")
    w(
        f"{'z [m]':>8} {'delay [s]':>9} {'K onset':>12} {'K unstable':>12} {'w [rad/s]':>10} "
        f"{'z/(e tau)':>10} {'z pi/(2tau)':>11}\n"
    )
    for c in continuous:
        ref1 = c.z / (math.e * c.delay) if c.delay else None
        ref2 = c.z * math.pi / (2 * c.delay) if c.delay else None
        w(
            f"{c.z:8.4g} {c.delay:9.4g} {_fmt(c.onset_gain, '12.6g')} "
            f"{_fmt(c.instability_gain, '12.6g')} {_fmt(c.crossing_frequency, '10.4g')} "
            f"{_fmt(ref1, '10.4g')} {_fmt(ref2, '11.4g')}\n"
        )
    w("  (last two columns: exact delay, no drag, hover -- for comparison)\n")
    for path in written:
        w(f"wrote {path}\n")
    return 0
