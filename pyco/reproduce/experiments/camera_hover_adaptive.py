"""The adaptive hover with the rendered camera in the loop, beside the same loop with an ideal observer
carrying the camera's measured noise, and the ablation of the safeguards and of the covariance's pairing."""

from __future__ import annotations

import numpy as np

from ...plots import figure_rows
from ..compare import compare, compare_fit, describe_fit
from ..context import SCENARIOS, failed
from ..figures import fit_line_plot, save
from .common import converged_fit, settings

NAME = "camera_hover_adaptive"
PATH = SCENARIOS / "camera_hover_adaptive.toml"
#: the camera hover's converged gains should lie within this relative band of the ideal loop's (issue 17)
CAMERA_BAND = 0.25
#: the height of the camera run with the published configuration (full run) or of its ideal stand-in
PUBLISHED_Z0 = 4.0
IDEAL = ['observer.kind="ideal"']  # the same period, delay, filter, pairing and law

#: the camera hover's ablation: (key, label, overrides on top of the shipped scenario, keys removed from
#: the scenario: "unset", the published law has none of them)
CAMERA_ABLATION: tuple[tuple[str, str, list[str], list[str]], ...] = (
    (
        "published",
        "the paper's law, default pairing (1 frame), no floors",
        ["covariance.pairing_offset=1"],
        ["adaptive.gain_min", "adaptive.used_gain_min"],
    ),
    ("floors", "default pairing + floors on K' and K (1 m/s)", ["covariance.pairing_offset=1"], []),
    (
        "one_sided",
        "default pairing + the author's one-sided clip (error_min = -cov_ref)",
        ["covariance.pairing_offset=1", "adaptive.error_min=-0.05"],
        [],
    ),
    (
        "both_sides",
        "default pairing + a clip on both sides (error_clip = cov_ref)",
        ["covariance.pairing_offset=1", "adaptive.error_clip=0.05"],
        [],
    ),
    ("pairing3", "pairing 3 frames, no floors", [], ["adaptive.gain_min", "adaptive.used_gain_min"]),
    ("shipped", "pairing 3 frames + floors (the shipped scenario)", [], []),
    ("pairing2", "pairing 2 frames + floors", ["covariance.pairing_offset=2"], []),
    ("pairing4", "pairing 4 frames + floors", ["covariance.pairing_offset=4"], []),
    (
        "shipped_one_sided",
        "shipped + the author's one-sided clip (error_min = -cov_ref)",
        ["adaptive.error_min=-0.05"],
        [],
    ),
)


def _span(values, spec) -> str:
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo} to {hi}"


def _stops(runs) -> dict:
    """``{stop: count}`` of camera-hover rows; a runaway counted by its envelope's cause (``runaway (height)``)."""
    out: dict = {}
    for x in runs:
        key = x["stop_reason"]
        if key == "runaway":
            key = f"runaway ({x.get('runaway_cause') or 'unknown cause'})"
        out[key] = out.get(key, 0) + 1
    return out


def _stops_text(stops: dict) -> str:
    return ", ".join(f"{n} {k}" for k, n in sorted(stops.items()))


def _camera_run(path, overrides, unset=()) -> tuple:
    """One hover run (``unset``: "table.key" removed from the file first): its summary row and result."""
    from ... import scenario as sc
    from ...scenario.load import from_dict, read_toml

    raw = read_toml(path)
    for k in unset:
        table, key = k.split(".")
        raw.get(table, {}).pop(key, None)
    scn = from_dict(raw, overrides, path)
    r = sc.run(scn)
    s = r.summary()
    row = {
        "stop_reason": s["stop_reason"],
        "converged_gain": s.get("converged_gain"),
        "converged_height": s.get("converged_height"),
        "final_height": s.get("final_height"),
        "final_vz": s.get("final_vz"),
        "final_gain": s.get("final_gain"),
        "end_time": s.get("end_time"),
        "max_height": float(np.nanmax(r["z"])),
        "min_gain": float(np.nanmin(r["gain"])),
        "max_gain": float(np.nanmax(r["gain"])),
        "gain_nonpositive": int(np.count_nonzero(r["gain"] <= 0.0)),
        # the envelope's stop (its one-line message, as in a sweep's row): the cause of a runaway
        "runaway": (s.get("runaway") or {}).get("message"),
        "runaway_cause": (s.get("runaway") or {}).get("cause"),
    }
    if s["stop_reason"] == "end_time":
        row["hold"] = _hold_criteria(r, scn)
    return row, r


def _hold_criteria(r, scn) -> dict:
    """Why a hover ran to its end time without converging: the supervisor's criteria
    (:meth:`pyco.components.supervisor.Supervisor.converged`) over every hold window of the run's
    second half, each at its best.

    ``cov_error``: the smallest, over the windows, of the largest |mean covariance error| of the
    window and of its halves (converged needs < ``epsilon``); ``gain_range``: the smallest range of the
    gain over its mean (needs <= ``gain_tolerance``); ``both``: whether one window met both; beside
    them the mean, 5th and 95th percentile of the covariance and the gain's range over that half.
    """
    from numpy.lib.stride_tricks import sliding_window_view as windows

    T = scn.controller.period or scn.observer.period
    sup, ad = scn.supervisor, scn.adaptive
    t, cov = r.at_samples("cov", T)
    _, gain = r.at_samples("gain", T)
    late = t >= t[-1] / 2
    cov, gain = cov[late], gain[late]
    n = max(2, int(np.floor(sup.hold_time / T + 1e-9)) + 1)
    err = ad.cov_ref - cov
    if len(err) < n:
        return {}
    e, g = windows(err, n), windows(gain, n)
    half = n // 2
    worst = np.max(np.abs([e.mean(axis=1), e[:, :half].mean(axis=1), e[:, half:].mean(axis=1)]), axis=0)
    spread = (g.max(axis=1) - g.min(axis=1)) / g.mean(axis=1)
    return {
        "hold_time": sup.hold_time,
        "epsilon": sup.epsilon,
        "gain_tolerance": sup.gain_tolerance,
        "cov_error": float(worst.min()),
        "gain_range": float(spread.min()),
        "both": bool(np.any((worst < sup.epsilon) & (spread <= sup.gain_tolerance))),
        "cov_mean": float(np.mean(cov)),
        "cov_p5": float(np.percentile(cov, 5)),
        "cov_p95": float(np.percentile(cov, 95)),
        "gain_min": float(np.min(gain)),
        "gain_max": float(np.max(gain)),
    }


def _hold_text(h: dict) -> str:
    """A sentence part on :func:`_hold_criteria`: which of the supervisor's criteria the hover missed."""
    if not h:
        return "the run was shorter than a hold window"
    miss = []
    if h["cov_error"] >= h["epsilon"]:
        miss.append(
            f"no hold window of {h['hold_time']:g} s has a mean covariance error below epsilon = {h['epsilon']:g} "
            f"N/s (best {h['cov_error']:.3g})"
        )
    if h["gain_range"] > h["gain_tolerance"]:
        miss.append(
            f"the gain never settles within {h['gain_tolerance']:.0%} over a hold window "
            f"(best {h['gain_range']:.1%} of its mean; {h['gain_min']:.3g} - {h['gain_max']:.3g} m/s)"
        )
    if not miss:
        miss.append(
            "the covariance and the gain settle, but not in the same hold window"
            if not h["both"]
            else "the covariance and the gain settle together; the mean theta is off 0"
        )
    return (
        "over the second half of the run "
        + " and ".join(miss)
        + f", the covariance swinging {h['cov_p5']:+.3f} - {h['cov_p95']:+.3f} N/s (5th - 95th percentile, "
        f"mean {h['cov_mean']:+.3f})"
    )


def _flow_error(r, period) -> dict:
    """The camera's theta against the true theta at its frames (after 1 s): noise, scale, jumps."""
    t, meas = r.at_samples("observer.theta_z", period)
    _, true = r.at_samples("theta_z", period)
    keep = t > 1.0
    m, tr = meas[keep], true[keep]
    err = m - tr
    scale = float(np.dot(tr, m) / np.dot(tr, tr)) if np.dot(tr, tr) > 0 else float("nan")
    return {
        "noise_std": float(np.std(err)),
        "residual_std": float(np.std(m - scale * tr)),
        "scale": scale,
        "max_abs_error": float(np.max(np.abs(err))),
        "max_step": float(np.max(np.abs(np.diff(m)))),
        "max_true_step": float(np.max(np.abs(np.diff(tr)))),
    }


def _pairing_diagnostic(r, period, tau, span=20.0) -> dict | None:
    """The covariance the monitor would compute with each pairing offset, over the first ``span`` s of
    the large oscillation after the onset (from the first frame with |true theta| > 0.1 1/s): thrust
    u[k] against the low-passed theta (what the monitor sees) and the raw camera theta, captured j
    frames later; with the oscillation's period and the filter's lag atan(w tau)/w in frames."""
    t, u = r.at_samples("thrust", period)
    _, true = r.at_samples("theta_z", period)
    _, raw = r.at_samples("observer.theta_z", period)
    _, vz = r.at_samples("vz", period)
    filt = r.at_samples("filter.y", period)[1] if "filter.y" in r else raw
    big = np.flatnonzero(np.abs(true) > 0.1)
    if not len(big):
        return None
    w = (t >= t[big[0]]) & (t < t[big[0]] + span)
    u, raw, filt, vz, tw = u[w], raw[w], filt[w], vz[w], t[w]
    up = tw[1:][(vz[:-1] < 0) & (vz[1:] >= 0)]
    osc = float(np.mean(np.diff(up))) if len(up) > 2 else float("nan")
    omega = 2 * np.pi / osc
    n = len(u)
    return {
        "from": float(t[big[0]]),
        "span": span,
        "period": osc,
        "filter_lag_frames": float(np.arctan(omega * tau) / omega / period),
        "cov_filtered": {j: float(np.cov(u[: n - j], filt[j:])[0, 1]) for j in range(5)},
        "cov_raw": {j: float(np.cov(u[: n - j], raw[j:])[0, 1]) for j in range(5)},
    }


# --------------------------------------------------------------------------- runs
def _camera_and_ideal(ctx, heights, period) -> tuple[list, list]:
    """At each height the camera hover (written to the output folder) and the ideal loop with its noise."""
    rows, ideal_rows = [], []
    with ctx.meter(NAME, 2 * len(heights), "runs") as meter:
        for i, z0 in enumerate(heights):
            row, r = _camera_run(PATH, [f"plant.parameters.z0={z0}"])
            r.write(ctx.out / NAME / f"z0_{z0:g}", plot=False)
            row.update({"plant.parameters.z0": z0, **_flow_error(r, period)})
            rows.append(row)
            irow, _ = _camera_run(PATH, [f"plant.parameters.z0={z0}", *IDEAL, f"observer.noise_std={row['noise_std']}"])
            irow["plant.parameters.z0"] = z0
            ideal_rows.append(irow)
            meter.update(2 * i + 2)
    return rows, ideal_rows


def _ablation_runs(heights, noise) -> list[list[dict]]:
    """The ablation, in the ideal loop with the camera's timing and noise (cheap), at each height."""
    return [
        [
            _camera_run(PATH, [f"plant.parameters.z0={z0}", *IDEAL, f"observer.noise_std={noise}", *over], unset)[0]
            for z0 in heights
        ]
        for _, _, over, unset in CAMERA_ABLATION
    ]


def _published(ctx, noise, period, tau) -> tuple:
    """The published configuration with the camera itself (full run), and the pairing measured in a run."""
    _, _, over, unset = CAMERA_ABLATION[0]
    z0 = PUBLISHED_Z0
    if not ctx.quick:
        pub, rp = _camera_run(PATH, [f"plant.parameters.z0={z0}", *over], unset)
        return (
            {"z0": z0, **pub},
            _pairing_diagnostic(rp, period, tau),
            (f"the camera run with the published configuration from {z0:g} m"),
        )
    ov = [f"plant.parameters.z0={z0}", *IDEAL, f"observer.noise_std={noise}", *over]
    pairing = _pairing_diagnostic(_camera_run(PATH, ov, unset)[1], period, tau)
    return None, pairing, f"the ideal loop with the published configuration from {z0:g} m"


def run(ctx) -> dict:
    from ... import scenario as sc

    scn = sc.load(PATH)
    heights = [2.0, 4.0, 6.0, 8.0, 10.0] if not ctx.quick else [2.0, 6.0, 10.0]
    # the ablation runs the ideal loop (0.1 - 0.5 s a run); --quick over two heights
    ablation_heights = heights if not ctx.quick else [2.0, 6.0]
    period = scn.observer.period
    rows, ideal_rows = _camera_and_ideal(ctx, heights, period)
    noise = float(np.median([r["noise_std"] for r in rows]))
    published, pairing, source = _published(ctx, noise, period, scn.observer.filter_tau)
    return {
        "quick": ctx.quick,
        "rows": rows,
        "ideal_rows": ideal_rows,
        "noise": noise,
        "ablation_heights": ablation_heights,
        "ablation_runs": _ablation_runs(ablation_heights, noise),
        "camera_published": published,
        "pairing": pairing,
        "pairing_source": source,
        "cov_ref": scn.adaptive.cov_ref,
    }


# --------------------------------------------------------------------------- numbers
def _ablation_row(label, over, unset, runs, heights) -> dict:
    return {
        "label": label,
        "overrides": over,
        "unset": unset,
        "converged": sum(x["stop_reason"] == "converged" for x in runs),
        "runs": len(runs),
        "max_height_over_z0": max(x["max_height"] / z0 for x, z0 in zip(runs, heights, strict=True)),
        "min_gain": min(x["min_gain"] for x in runs),
        "max_gain": max(x["max_gain"] for x in runs),
        "gain_nonpositive": sum(x["gain_nonpositive"] for x in runs),
        "errors": sum(x["stop_reason"] == "error" for x in runs),
        # how the runs ended; a runaway by the cause the envelope gave (height, gain_sign, gain)
        "stops": _stops(runs),
        "holds": [x["hold"] for x in runs if "hold" in x],
        "max_final_over_limit": max(
            (x["final_height"] or 0.0) / (3 * z0 + 10) for x, z0 in zip(runs, heights, strict=True)
        ),
    }


def _against_ideal(rows, ideal_rows) -> tuple[list, list, list]:
    """Rows comparing each camera hover with the ideal loop from the same z0; the gain and K/z ratios."""
    comps, ratios, kz = [], [], []
    for r, ir in zip(rows, ideal_rows, strict=True):
        z0 = r["plant.parameters.z0"]
        comps.append(
            compare(
                f"z0 = {z0:g} m: converged gain, camera against the ideal loop",
                r["converged_gain"],
                ir["converged_gain"],
                "m/s",
                what="ideal loop, camera noise",
            )
        )
        if r["converged_gain"] is None or ir["converged_gain"] is None:
            continue
        ratios.append((z0, r["converged_gain"] / ir["converged_gain"]))
        kz_cam, kz_ideal = (x["converged_gain"] / x["converged_height"] for x in (r, ir))
        kz.append((z0, kz_cam / kz_ideal))
        comps.append(
            compare(
                f"z0 = {z0:g} m: converged K/z, camera against the ideal loop",
                kz_cam,
                kz_ideal,
                "1/s",
                what="ideal loop, camera noise",
            )
        )
    return comps, ratios, kz


def _fail_why(r) -> str:
    return (
        f"did not converge (highest {r['max_height']:.1f} m, smallest gain {r['min_gain']:.2f} m/s"
        + (f"; {_hold_text(r['hold'])}" if "hold" in r else "")
        + ")"
    )


def _ablation_table(ablation, noise, heights) -> str:
    table = [
        "Ablation (ideal observer, camera timing and noise "
        f"{noise:.4f} 1/s, z0 = " + ", ".join(f"{z:g}" for z in heights) + " m):",
        "",
        "| configuration | converged | highest z / z0 | smallest gain K [m/s] | largest gain K [m/s] "
        "| samples with K <= 0 | runs failed |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in ablation:
        table.append(
            f"| {a['label']} | {a['converged']} of {a['runs']} | {a['max_height_over_z0']:.3g} | "
            f"{a['min_gain']:.3g} | {a['max_gain']:.3g} | {a['gain_nonpositive']} | {a['errors']} |"
        )
    return "\n".join(table) + (
        "\n\nThe paper's law as published: `adaptive.gain_min = 0`, no `used_gain_min`, `error_min`, "
        "`error_clip` or `error_max`, `observer.jump_max` unset, `covariance.pairing_offset = 1` (the "
        "first row). 'runs failed': the FMU stopped on non-finite derivatives (see the largest gain)."
    )


def _ablation_failed(runs_of, heights) -> list[dict]:
    """The ablation's runs that did not converge (every run of the experiment is counted)."""
    out = []
    for (_, label, _, _), runs in zip(CAMERA_ABLATION, runs_of, strict=True):
        for x, z0 in zip(runs, heights, strict=True):
            if x["stop_reason"] == "converged":
                continue
            why = "ran away" if x["stop_reason"] == "runaway" else "did not converge"
            out.append(
                {
                    **{k: x.get(k) for k in ("stop_reason", "end_time", "final_height", "final_vz", "final_gain")},
                    "values": {"configuration": label, "z0": z0},
                    "why": f"ablation: {why}",
                    "runaway": x.get("runaway"),
                }
            )
    return out


def numbers(data) -> dict:
    rows, ideal_rows = data["rows"], data["ideal_rows"]
    fit, ifit = converged_fit(rows), converged_fit(ideal_rows)
    comps, ratios, kz = _against_ideal(rows, ideal_rows)
    comps += compare_fit("camera hover", fit, None)
    heights = data["ablation_heights"]
    ablation = [
        _ablation_row(label, over, unset, runs, heights)
        for (_, label, over, unset), runs in zip(CAMERA_ABLATION, data["ablation_runs"], strict=True)
    ]
    fails = failed(rows, lambda r: r["stop_reason"] == "converged", ["plant.parameters.z0"], _fail_why)
    fails += [
        {**f, "why": f"the ideal loop with the camera's noise: {f['why']}"}
        for f in failed(ideal_rows, lambda r: r["stop_reason"] == "converged", ["plant.parameters.z0"], _fail_why)
    ]
    fails += _ablation_failed(data["ablation_runs"], heights)
    pub = data["camera_published"]
    if pub is not None and pub["stop_reason"] != "converged":
        fails += failed([pub], lambda r: False, ["z0"], lambda r: "the camera with the published law: did not converge")
    return {
        "title": "Hover with adaptive gain, thrust-commanded plant, rendered camera in the loop",
        "section": "Real-world experiments (the paper's drone with a camera); here a simulation of a "
        "thrust-commanded plant with a rendered camera and OpenCV flow, beside the same loop with an "
        "ideal observer",
        "comparisons": comps,
        "failed": fails,
        "fits": {"converged height = a K + b": fit, "ideal loop: converged height = a K + b": ifit},
        "settings": settings(PATH),
        "notes": _ablation_table(ablation, data["noise"], heights),
        "rows": rows,
        "ideal_rows": ideal_rows,
        "ablation": ablation,
        "camera_published": data["camera_published"],
        "pairing": data["pairing"],
        "_camera": {
            "ratios": ratios,
            "kz": kz,
            "quick": data["quick"],
            "pairing_source": data["pairing_source"],
            "cov_ref": data["cov_ref"],
        },
        "_data": {
            "camera": [r for r in rows if r["stop_reason"] == "converged"],
            "ideal": [r for r in ideal_rows if r["stop_reason"] == "converged"],
            "fit": fit,
            "ideal_fit": ifit,
            "failed": [r for r in rows if r["stop_reason"] != "converged"],
        },
    }


# --------------------------------------------------------------------------- prose
def _abl(rec, key) -> dict:
    return rec["ablation"][[k for k, *_ in CAMERA_ABLATION].index(key)]


def prose(rec) -> list[str]:
    c = rec["_camera"]
    out = [_count_sentence(rec["rows"]), *_flow_sentences(rec)]
    out.append(describe_fit("Camera hover", rec["fits"]["converged height = a K + b"], None, quick=c["quick"]))
    out.append(
        describe_fit(
            "The same loop with the ideal observer",
            rec["fits"]["ideal loop: converged height = a K + b"],
            None,
            quick=c["quick"],
        )
    )
    out += [_mechanism_sentence(rec), _margin_sentence(rec), _safeguard_sentence(rec)]
    out += [_hold_sentence(a, c["cov_ref"]) for a in rec["ablation"] if any(a["holds"])]
    if rec["pairing"] is not None:
        out.append(_pairing_sentence(rec["pairing"], c["pairing_source"]))
    if rec["camera_published"] is not None:
        out.append(_published_sentence(rec["camera_published"]))
    return out


def _count_sentence(rows) -> str:
    conv = [r for r in rows if r["stop_reason"] == "converged"]
    envelope = [r for r in rows if r["max_height"] > 2 * r["plant.parameters.z0"] + 5]
    first = (
        f"{len(conv)} of {len(rows)} camera hovers converged (z0 = "
        + ", ".join(f"{r['plant.parameters.z0']:g}" for r in rows)
        + f" m); the highest any run flew is {max(r['max_height'] / r['plant.parameters.z0'] for r in rows):.2f} z0"
        f" ({len(envelope)} above 2 z0 + 5 m); the smallest gain used is {min(r['min_gain'] for r in rows):.2f} m/s."
    )
    return first


def _flow_sentences(rec) -> list[str]:
    """The camera's flow against the true theta; the camera's gains against the ideal loop's."""
    rows, ideal_rows, c = rec["rows"], rec["ideal_rows"], rec["_camera"]
    out = [
        "The camera's theta minus the true theta at its frames: std "
        + ", ".join(f"{r['noise_std']:.4f}" for r in rows)
        + " 1/s; a least-squares scale of "
        + ", ".join(f"{r['scale']:.3f}" for r in rows)
        + " with a residual std of "
        + ", ".join(f"{r['residual_std']:.4f}" for r in rows)
        + " 1/s; largest frame-to-frame change of the camera's theta "
        + f"{max(r['max_step'] for r in rows):.3f} 1/s against {max(r['max_true_step'] for r in rows):.3f} 1/s "
        "of the true theta: the camera makes no jumps here, so jump rejection has nothing to reject "
        "(off in the scenario; its mechanism is tested on its own)."
    ]
    if c["ratios"]:
        out += [_ideal_sentence(rows, ideal_rows, c), _band_sentence(rows, ideal_rows, c)]
    return out


def _ideal_sentence(rows, ideal_rows, c) -> str:
    iconv = [r for r in ideal_rows if r["stop_reason"] == "converged"]
    return (
        f"{len(iconv)} of {len(ideal_rows)} runs of the same loop with an ideal observer carrying the camera's "
        "measured noise converged; converged gain camera / ideal: "
        + ", ".join(f"{q:.2f} (z0 = {z0:g} m)" for z0, q in c["ratios"])
        + ". The runs from the same z0 settle at different heights (the first oscillation after the onset "
        "moves the vehicle): converged heights camera "
        + ", ".join(f"{r['converged_height']:.2f}" for r in rows if r["converged_height"] is not None)
        + " m, ideal "
        + ", ".join(f"{r['converged_height']:.2f}" for r in ideal_rows if r["converged_height"] is not None)
        + " m; at the same height, i.e. per converged height, (K/z) camera / (K/z) ideal: "
        + ", ".join(f"{q:.2f} (z0 = {z0:g} m)" for z0, q in c["kz"])
        + "."
    )


def _band_sentence(rows, ideal_rows, c) -> str:
    ratios, kz = c["ratios"], c["kz"]
    settled = {r["plant.parameters.z0"]: r["converged_height"] for r in rows}
    settled_ideal = {r["plant.parameters.z0"]: r["converged_height"] for r in ideal_rows}
    off = [(z0, q) for z0, q in ratios if abs(q - 1) > CAMERA_BAND]
    off_kz = [(z0, q) for z0, q in kz if abs(q - 1) > CAMERA_BAND]
    not_kz = "" if not off_kz else " (not at z0 = " + ", ".join(f"{z:g} m: {q - 1:+.0%}" for z, q in off_kz) + ")"
    not_gain = (
        " (not at z0 = "
        + "; ".join(
            f"{z:g} m: {q - 1:+.0%}, where the camera run settled at {settled[z]:.2f} m and the ideal "
            f"one at {settled_ideal[z]:.2f} m"
            for z, q in off
        )
        + ")"
        if off
        else ""
    )
    return (
        f"Within {CAMERA_BAND:.0%} of the ideal loop: K/z (the gain at the same height) at "
        f"{len(kz) - len(off_kz)} of {len(kz)} heights"
        + not_kz
        + f"; the converged gains from the same z0 at {len(ratios) - len(off)} of {len(ratios)}"
        + not_gain
        + "."
    )


def _mechanism_sentence(rec) -> str:
    base, fix, pairing = _abl(rec, "published"), _abl(rec, "shipped"), rec["pairing"]
    lag = f"{pairing['filter_lag_frames']:.2f} frames" if pairing is not None else "its lag"
    sign = (
        f"; the gain went through zero at {base['gain_nonpositive']} samples (min {base['min_gain']:.3g} m/s)."
        if base["gain_nonpositive"]
        else f"; the gain stayed positive until the stop (smallest {base['min_gain']:.3g} m/s)."
    )
    return (
        f"Mechanism of the old fly-aways (ablation below, the ideal loop with the camera's timing and noise): "
        f"with the default pairing the covariance pairs each thrust with a low-passed theta that lags it "
        f"by the filter ({lag}), so in the large oscillation after the onset the covariance is negative, "
        f"the law raises the gain while the vehicle oscillates (largest gain {base['max_gain']:.0f} m/s) and it "
        f"climbs (up to {base['max_height_over_z0']:.2f} z0); {base['converged']} of {base['runs']} converge; "
        f"the runs end: {_stops_text(base['stops'])}"
        + sign
        + f" Pairing 3 frames later (1 + the filter's lag + half a frame, rounded) with the floors: "
        f"{fix['converged']} of {fix['runs']} converge, highest {fix['max_height_over_z0']:.2f} z0."
    )


def _margin_sentence(rec) -> str:
    two, fix, four = _abl(rec, "pairing2"), _abl(rec, "shipped"), _abl(rec, "pairing4")
    return (
        f"The pairing offset's margin: 2 frames converge {two['converged']} of {two['runs']} (highest "
        f"{two['max_height_over_z0']:.2f} z0; {_stops_text(two['stops'])}), 3 frames {fix['converged']} of "
        f"{fix['runs']}, 4 frames {four['converged']} of {four['runs']} (highest {four['max_height_over_z0']:.2f} z0)."
    )


def _safeguard_sentence(rec) -> str:
    base, floors, fix = _abl(rec, "published"), _abl(rec, "floors"), _abl(rec, "shipped")
    one_sided, both, shipped_one_sided = _abl(rec, "one_sided"), _abl(rec, "both_sides"), _abl(rec, "shipped_one_sided")
    if base["gain_nonpositive"]:
        floor_text = (
            f"the floors on K' and K keep the loop's sign ({floors['gain_nonpositive']} samples with K <= 0 "
            f"against {base['gain_nonpositive']} without them, smallest gain {floors['min_gain']:.3g} m/s)"
        )
    else:
        floor_text = (
            f"the floors on K' and K (1 m/s) are not reached here: without them the gain stays positive too "
            f"(smallest {base['min_gain']:.3g} m/s, with them {floors['min_gain']:.3g} m/s; the floors' mechanism "
            "is tested on its own, tests/test_safeguards.py)"
        )
    return (
        f"The safeguards against the failures they address: {floor_text}; they do not stop the climb (up to "
        f"{floors['max_height_over_z0']:.2f} z0, {floors['converged']} of {floors['runs']} converge; "
        f"{_stops_text(floors['stops'])}): they address the symptom, not the cause. The author's one-sided clip "
        f"(error_min = -cov_ref) caps the lowering of the gain but not its raising, which this covariance "
        f"(negative in a large oscillation) drives: highest {one_sided['max_height_over_z0']:.2f} z0, largest gain "
        f"{one_sided['max_gain']:.0f} m/s, {one_sided['converged']} of {one_sided['runs']} converge "
        f"({_stops_text(one_sided['stops'])}); on the shipped scenario it lets the runs climb to "
        f"{shipped_one_sided['max_height_over_z0']:.2f} z0 against {fix['max_height_over_z0']:.2f} z0 without it "
        f"(the author's covariance, of the thrust and the divergence it was computed from, is about "
        f"-K var(divergence) <= 0, so his raising side is bounded by the set point). "
        f"A clip on both sides (error_clip = cov_ref) bounds the climb "
        f"to {both['max_height_over_z0']:.2f} z0 but converges {both['converged']} of {both['runs']} "
        f"({_stops_text(both['stops'])})."
    )


#: (covariance held in every run, gain settled in every run) -> what failed
VERDICT = {
    (True, False): "the covariance holds its set point; the gain does not settle within the tolerance in "
    "every run (it hunts about its edge).",
    (False, True): "the gain settles but the covariance does not hold its set point.",
    (False, False): "in some run the covariance does not hold its set point, in some the gain does not settle.",
    (True, True): "each settles in some window, not both in the same one (or the mean theta is off 0).",
}


def _hold_sentence(a, cov_ref) -> str:
    hs = [h for h in a["holds"] if h]
    h0 = hs[0]
    held = (all(h["cov_error"] < h["epsilon"] for h in hs), all(h["gain_range"] <= h["gain_tolerance"] for h in hs))
    return (
        f"Ablation, {a['label']}: its {len(hs)} run{'s' if len(hs) != 1 else ''} that reached the end time "
        f"without converging, over the second half of each run, best hold window ({h0['hold_time']:g} s): "
        f"mean covariance error {_span([h['cov_error'] for h in hs], '.3g')} N/s (converged needs < "
        f"{h0['epsilon']:g}), gain range {_span([100 * h['gain_range'] for h in hs], '.1f')} % of its mean "
        f"(needs <= {h0['gain_tolerance']:.0%}); the covariance's mean "
        f"{_span([h['cov_mean'] for h in hs], '+.3f')} N/s against the set point {cov_ref:g}, "
        f"swinging {min(h['cov_p5'] for h in hs):+.3f} - {max(h['cov_p95'] for h in hs):+.3f} N/s "
        "(5th - 95th percentile): " + VERDICT[held]
    )


def _pairing_sentence(pairing, source) -> str:
    pf, pr = pairing["cov_filtered"], pairing["cov_raw"]
    return (
        f"The pairing, measured ({source}, the {pairing['span']:g} s of large oscillation from "
        f"{pairing['from']:.1f} s, period {pairing['period']:.2f} s): the covariance of the thrust u[k] with "
        f"the low-passed theta captured j frames later is "
        + ", ".join(f"{pf[j]:+.3f}" for j in range(1, 5))
        + " N/s for j = 1..4, with the unfiltered theta "
        + ", ".join(f"{pr[j]:+.3f}" for j in range(1, 5))
        + f" N/s; the filter's lag at this period is {pairing['filter_lag_frames']:.2f} frames. With the "
        + (
            "default j = 1 the law sees a negative covariance in an oscillation far beyond the edge."
            if pf[1] < 0
            else f"default j = 1 the covariance is {pf[1]:+.3f} N/s here, not negative."
        )
    )


def _published_sentence(cp) -> str:
    ends = cp["stop_reason"] + (f" ({cp['runaway']})" if cp.get("runaway") else "")
    same = cp["stop_reason"] != "converged"
    return (
        f"The camera itself with the published configuration (z0 = {cp['z0']:g} m) "
        + ("fails as the ideal loop does" if same else "converges")
        + f": {ends} at {cp['end_time']:.0f} s, highest {cp['max_height']:.1f} m, "
        f"{cp['gain_nonpositive']} samples with K <= 0 (smallest gain {cp['min_gain']:.3g} m/s)"
        + (": the camera is not the cause, the loop's covariance pairing is." if same else ".")
    )


# --------------------------------------------------------------------------- figure
def figure(out, name, d, title) -> list[str]:
    """Converged (K, z) of the camera and of the ideal loop; not drawn without a converged camera run
    (the report's failed-run list then gives their final states)."""
    if not d.get("camera"):
        return []
    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    top = 1.0
    for key, style, label in (("camera", "o", "camera"), ("ideal", "x", "ideal observer, camera noise")):
        K = np.array([r["converged_gain"] for r in d.get(key, [])], float)
        Z = np.array([r["converged_height"] for r in d.get(key, [])], float)
        if len(K):
            ax.plot(K, Z, style, ms=6, label=label)
            top = max(top, float(K.max()) * 1.1)
    xs = np.linspace(0.0, top, 50)
    fit_line_plot(ax, xs, d.get("fit"), "k--", "camera")
    fit_line_plot(ax, xs, d.get("ideal_fit"), "b:", "ideal")
    ax.set_xlabel("gain K at convergence [m/s]")
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return save(fig, out, name)
