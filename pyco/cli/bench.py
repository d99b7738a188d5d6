"""``pyco bench master`` and ``pyco bench vision``: benchmarks printing their figures."""

from __future__ import annotations

import json

from ..bench import PERIOD, bench_master, bench_recorder
from ..vision.bench import FRAME_RATE, SUMMARY_THETA, SUMMARY_Z, run_bench


def cmd_bench_master(args) -> int:
    """``pyco bench master [--steps N] [--json]`` (``--steps`` is checked by the parser: at least 100)."""
    r = bench_master(args.steps)
    keys = ("pyco_us_per_step", "fmpy_us_per_step", "plain_us_per_step", "ratio", "ratio_plain")
    if args.json:
        print(json.dumps({k: round(r[k], 3) for k in keys}))
    else:
        print(f"closed loop, {r['steps']} control steps of {PERIOD} s (best of 5, the three in turn, one process):")
        print(
            f"  pyco master       {r['pyco_us_per_step']:8.2f} us/step  (observer, P controller, covariance,"
            f" adaptive gain, plant FMU)"
        )
        print(f"  fmpy.simulate_fmu {r['fmpy_us_per_step']:8.2f} us/step  (same FMU, constant input)")
        print(f"  plain FMPy loop   {r['plain_us_per_step']:8.2f} us/step  (the same closed loop written inline)")
        print(f"  master / simulate_fmu {r['ratio']:6.2f}   (the project keeps it <= 1.3)")
        print(f"  master / plain loop   {r['ratio_plain']:6.2f}   (the project keeps it <= 1.5)")
    return 0


def cmd_bench_recorder(args) -> int:
    """``pyco bench recorder [--hours H] [--no-compare] [--json]``."""
    r = bench_recorder(args.hours, compare=not args.no_compare)
    if args.json:
        print(json.dumps(r))
        return 0
    print("peak memory of the bench's hover (T = 0.03 s, every signal recorded), a fresh process each, no plot:")
    for key in ("short", "long", "in_memory"):
        if key in r:
            x = r[key]
            how = "in memory" if key == "in_memory" else "streamed"
            print(
                f"  {x['end_time']:>9g} s {how:9}: {x['peak_mib']:8.1f} MiB peak RSS, {x['rows']} rows, "
                f"stop {x['stop_reason']}"
            )
    print(f"  streamed long - short: {r['difference_mib']:+.1f} MiB   (the project keeps it within 20 MiB)")
    if "files_equal" in r:
        same = ", ".join(f"{k} {'equal' if v else 'DIFFERENT'}" for k, v in r["files_equal"].items())
        print(f"  streamed vs in-memory files of the long run: {same}")
    return 0


def cmd_bench_vision(args) -> int:
    """``pyco bench vision [--frames N] [--json]``."""
    res = run_bench(frames=args.frames)
    if getattr(args, "json", False):
        print(
            json.dumps(
                {
                    "fps": {k: round(v, 1) for k, v in res["fps"].items()},
                    "flow_vs_opencv": {
                        k: {
                            "ratio": round(v["ratio"], 3),
                            "pyco_us": round(v["pyco_s_per_frame"] * 1e6, 1),
                            "opencv_us": round(v["opencv_s_per_frame"] * 1e6, 1),
                        }
                        for k, v in res["flow_vs_opencv"].items()
                    },
                    "theta_z": {
                        "bias_rel": round(res["theta_z"]["bias_rel"], 5),
                        "rmse": round(res["theta_z"]["rmse"], 5),
                    },
                    "theta_x": {
                        "bias_rel": round(res["theta_x"]["bias_rel"], 5),
                        "rmse": round(res["theta_x"]["rmse"], 5),
                    },
                }
            )
        )
        return 0
    print("pyco bench vision: camera + optical flow (Shi-Tomasi, pyramidal LK, flow-field fit)")
    print(f"  frame pairs at {FRAME_RATE:g} frames/s, 160x120, fov 60 deg, max 40 corners, constant velocity;")
    print("  truth = v/z at the newer frame; bias_rel = sum(e*theta)/sum(theta^2); rmse in 1/s")
    print()
    hdr = (
        f"  {'|theta|<=':>9} {'z [lo,hi)':>12} {'valid':>6}  {'tz bias_rel':>11} {'tz bias':>8} {'tz rmse':>8}"
        f"  {'tx bias_rel':>11} {'tx bias':>8} {'tx rmse':>8}"
    )
    print(hdr)
    for (tmax, lo, hi), b in res["bands"].items():
        z, x = b["theta_z"], b["theta_x"]
        print(
            f"  {tmax:>9g} {f'{lo:g}-{hi:g}':>12} {b['valid']:>6.1%}  {z['bias_rel']:>+11.4f} {z['bias']:>+8.4f}"
            f" {z['rmse']:>8.4f}  {x['bias_rel']:>+11.4f} {x['bias']:>+8.4f} {x['rmse']:>8.4f}"
        )
    print()
    z, x = res["theta_z"], res["theta_x"]
    print(
        f"  summary (|theta| <= {SUMMARY_THETA:g}, z {SUMMARY_Z[0]:g}-{SUMMARY_Z[1]:g} m, {z['n']} pairs, "
        f"valid {res['valid']:.1%}):"
    )
    ok = lambda c: "ok" if c else "MISSED"  # noqa: E731
    print(
        f"    theta_z: bias_rel {z['bias_rel']:+.4f}  rmse {z['rmse']:.4f} 1/s   "
        f"[target |bias_rel| < 0.02: {ok(abs(z['bias_rel']) < 0.02)}, rmse < 0.01: {ok(z['rmse'] < 0.01)}]"
    )
    rel = "; ".join(f"{k} {a:+.4f} / {b:+.4f}" for k, (a, b) in res["relations"].items())
    print(
        f"    theta_x: bias_rel {x['bias_rel']:+.4f}  rmse {x['rmse']:.4f} 1/s   "
        f"[target |bias_rel| < 0.02: {ok(abs(x['bias_rel']) < 0.02)}, rmse < 0.01: {ok(x['rmse'] < 0.01)}]"
    )
    print("  discrete relation, relative error of theta_z at -0.5 / +0.5 1/s (z 1-30 m):")
    print(f"    {rel}")
    print(f"  speed, one core, {args.frames} frame pairs of a descent (best of 3, measured in this run):")
    print("    estimate_flow against bare OpenCV on the same frames (goodFeaturesToTrack + one forward")
    print("    calcOpticalFlowPyrLK, same settings; pyco adds the prefilter, the backward check and the fit):")
    for k, v in res["flow_vs_opencv"].items():
        print(
            f"    {k:>8}: {v['pyco_s_per_frame'] * 1e6:7.0f} us against {v['opencv_s_per_frame'] * 1e6:7.0f} us"
            f"  ratio {v['ratio']:.2f}"
        )
    print("    whole camera steps (render + estimate) on this machine:")
    for k, v in res["fps"].items():
        print(f"    {k:>8}: {v:7.0f} frames/s")
    return 0
