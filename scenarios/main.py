"""The main job, the paper's whole scenario, through the packaged FMUs, in one command:

    PY=$(bash scripts/python-env.sh) && bash scripts/build-fmu.sh && "$PY" scenarios/main.py

By default, on the vehicle-dynamics host (scenarios/braking/vehicle_host.py):
1. builds the pythonfmu host FMUs (scenarios/build_hosts.py) into target/host-fmus/ if needed;
2. runs the braking train of the paper's Fig. 6 on four LocomotiveSection.fmu instances, the
   wagon and four CouplerDraftGear.fmu instances, DFC-E100 and 13A/QKX-100 with the FMU's
   defaults, over --seeds irregularity seeds, with the paper's ramp (10 s) and a slow one
   (100 s, up to the onset), two processes at a time;
3. runs the periodic chain of docs/model.md §5 (scenarios/braking/zigzag.py) for the theory
   on its own assumptions;
4. writes the `vehicle_host` key of target/results/braking/summary.json, vehicle_host_runs.json
   and vehicle_host_onsets.png;
5. runs the Fig. 4 impact (100 t at 4 and 9 km/h into each gear) into target/results/impact/;
6. prints the distributions beside the paper's numbers, the chain, and the impact.

--reduced-hosts runs the braking train on the reduced pythonfmu carbodies instead (the twelve
cases of braking/run.py CASES, 40 s at 1 ms and again at 0.5 ms for the convergence check;
<case>.csv/.png, angles.png, the cases' keys of summary.json, convergence.json, checks.json),
with --no-convergence and --cases.

Options: --seeds, --no-slow-ramp, --workers, --coupler-fmu.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import build_hosts  # noqa: E402
import cosim  # noqa: E402
from braking import run as braking  # noqa: E402
from braking import vehicle_host, zigzag  # noqa: E402
from impact import run as impact  # noqa: E402

FINE_STEP = 0.5e-3
STEP = 1e-3


def convergence_table(conv):
    lines = [f"{'case':<21} {'quantity':<38} {'1 ms':>11} {'0.5 ms':>11} {'change':>9}"]
    for case, c in conv.items():
        for key in braking.SUMMARY_KEYS:
            e = c[key]
            rel = "-" if e["rel_change"] is None else f"{e['rel_change'] * 100:+.2f} %"
            lines.append(f"{case:<21} {key:<38} {braking._fmt(key, e['coarse']):>11} "
                         f"{braking._fmt(key, e['fine']):>11} {rel:>9}")
        lines.append(f"{case:<21} {'coupler-4 force history, max |diff|':<38} "
                     f"{c['coupler4_force_history_max_abs_diff_N'] / 1e3:>20.1f} kN")
        lines.append(f"{case:<21} {'loco-side angle history, max |diff|':<38} "
                     f"{math.degrees(c['coupler4_angle_history_max_abs_diff_rad']):>19.3f} deg")
    return "\n".join(lines)


def checks_table(checks):
    lines = [f"{'case':<21} {'action-reaction':>16} {'momentum err':>13} {'energy err':>11} "
             f"{'(vs non-braking terms)':>23}"]
    for case, c in checks.items():
        lines.append(
            f"{case:<21} {c['max_force_residual_N']:>14.2g} N {c['momentum_error_rel'] * 100:>11.4f} % "
            f"{c['energy_error_rel'] * 100:>9.5f} % {c['energy_error_rel_non_braking'] * 100:>21.3f} %"
        )
    return "\n".join(lines)


def reduced_hosts(args, coupler_fmu):
    """The braking train on the reduced pythonfmu carbodies; prints its tables."""
    steps = [STEP] if args.no_convergence else [FINE_STEP, STEP]  # longest first
    jobs = [braking.job(c, step=h, t_end=40.0, coupler_fmu=coupler_fmu) for h in steps for c in args.cases]
    results = braking.run_jobs(jobs, workers=args.workers)
    coarse = {r["case"]: r for r in results if r["step"] == STEP}
    fine = {r["case"]: r for r in results if r["step"] == FINE_STEP}
    ordered = [coarse[c] for c in args.cases]

    summary = braking.write_results(ordered)
    checks = {}
    for r in ordered:
        checks[r["case"]] = {**r["checks"], **braking.bookkeeping(r)}
    (braking.RESULTS / "checks.json").write_text(json.dumps(checks, indent=2) + "\n")
    conv = {}
    if fine:
        for c in args.cases:
            conv[c] = braking.convergence(fine[c], coarse[c])
        (braking.RESULTS / "convergence.json").write_text(json.dumps(conv, indent=2) + "\n")

    print("Braking train (paper Fig. 6) on the reduced hosts, coupler 4, step 1 ms, 40 s; paper values from "
          "Xu et al. 2012:")
    print(braking.format_table(summary))
    print()
    print("The paper's mechanism side by side (Followers, ThroughGear, ElasticSlip), coupler 4:")
    print(braking.side_by_side_table(summary))
    if conv:
        print("Convergence, 1 ms against 0.5 ms:")
        print(convergence_table(conv))
        print()
    print("Physics checks over the 40 s (action-reaction: largest |F_a + F_b| at any coupler and step;")
    print("momentum: (dp + braking impulse)/braking impulse; energy: residual/kinetic energy lost):")
    print(checks_table(checks))
    print()
    for r in results:
        print(f"  {r['case']} at {r['step'] * 1e3:g} ms: {r['steps']} steps in {r['wall_s']:.1f} s")


def on_vehicle_host(args, coupler_fmu):
    """The braking train on the LocomotiveSection FMU as distributions over the seeds, and the
    periodic chain; prints their tables."""
    summary, runs = vehicle_host.distribution(seeds=range(1, args.seeds + 1), workers=args.workers,
                                              slow_ramp=not args.no_slow_ramp, coupler_fmu=coupler_fmu)
    chain = zigzag.summary()
    path = vehicle_host.write_distribution({**chain, **summary}, runs)
    print(f"Braking train (paper Fig. 6) on four LocomotiveSection.fmu, coupler 4, step 1 ms; paper values from "
          f"Xu et al. 2012 in brackets; {len(runs)} runs, written to {path.relative_to(cosim.ROOT)}:")
    print(vehicle_host.format_distribution(summary))
    print()
    print(zigzag.format_summary(chain))
    print(f"  the train's section 4 at the 1 deg onset: k = |F_a/F_b| "
          + ", ".join(f"{case} {e['onset_k_section4']['1deg']['median']:.3f}" for case, e in summary.items()
                      if e["onset_k_section4"]["1deg"])
          + " (median over the seeds)")
    print()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reduced-hosts", action="store_true", help="the braking train on the reduced pythonfmu hosts")
    ap.add_argument("--seeds", type=int, default=10, help="irregularity seeds 1..N on the vehicle host")
    ap.add_argument("--no-slow-ramp", action="store_true", help="vehicle host: skip the 100 s ramp runs")
    ap.add_argument("--cases", nargs="*", default=list(braking.CASES), choices=list(braking.CASES),
                    help="reduced hosts: the cases")
    ap.add_argument("--no-convergence", action="store_true", help="reduced hosts: skip the 0.5 ms runs")
    ap.add_argument("--workers", type=int, default=2, help="parallel processes for the braking runs")
    ap.add_argument("--coupler-fmu", default=None, help="default target/fmu/CouplerDraftGear.fmu")
    args = ap.parse_args(argv)

    wall0 = time.perf_counter()
    try:
        fmu = cosim.require_coupler_fmu(args.coupler_fmu)
    except FileNotFoundError as e:
        raise SystemExit(str(e))
    build_hosts.build()
    coupler_fmu = str(fmu)
    if args.reduced_hosts:
        reduced_hosts(args, coupler_fmu)
    else:
        on_vehicle_host(args, coupler_fmu)
    braking_wall = time.perf_counter() - wall0

    impact_results, impact_report = impact.run_all(coupler_fmu=coupler_fmu)
    print("Impact (paper Fig. 4), 100 t into a stop through one gear, step 0.1 ms:")
    print(impact.format_table(impact_results))
    print()
    print(f"braking {braking_wall:.0f} s, total {time.perf_counter() - wall0:.0f} s; results in "
          f"{cosim.RESULTS.relative_to(cosim.ROOT)}/")


if __name__ == "__main__":
    main()
