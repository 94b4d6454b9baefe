"""Head position from the pressure mat (dissertation §3.4), on simulated people.

    python benchmarks/bench_head_estimation.py [--json docs/benchmarks/head_estimation.json]
        [--images 50] [--seed 0]

The 8 synthetic people of :func:`taskcentric.bedside.estimation.study_people`
(52-95 kg, 1.60-1.87 m, four of each sex, individual segment proportions) each
lie down on the flat Autobed (a seeded session pose: where across the bed, a
slight skew, arms and legs apart, a head turn); the simulated mat streams 30
warm-up frames and 50 evaluated frames at 5 Hz, the pose drifting a little
between frames. Every estimator sees the same images through ``update``: the
dissertation's (lateral centre of pressure, head 25 cm from the mat's top,
30-sample median) and ours in each design (``body_fit`` = whole-body fit and
head refinement, the default; ``body_fit_fit`` without the refinement;
``body_fit_moments`` centre of pressure and principal axis only;
``body_fit_moments_head`` those plus the refinement; ``body_fit_median5`` the
default with a 5-image median). Errors against the true head centre: lateral
(y, the dissertation's measure: 5.00 +- 2.54 cm on 8 real people), along the
bed (x), 3-D, and the body's yaw. Also times the mat's image synthesis (wall
and thread CPU time). One core (BLAS pinned to one thread); the machine's load
average is recorded with the times, which a loaded machine inflates.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402

ESTIMATORS = ("cop", "body_fit", "body_fit_fit", "body_fit_moments", "body_fit_moments_head",
              "body_fit_median5")
DISSERTATION = {"error_y_mean_cm": 5.00, "error_y_std_cm": 2.54, "people": 8, "images": 400}
TARGETS = {"error_y_mean_cm": 2.5, "error_x_mean_cm": 3.0, "ms_per_image": 5.0}


def synthesis_times(n: int, seed: int) -> dict:
    """Time of one simulated frame (pose, load, sensor) [ms], flat and raised head rest."""
    from taskcentric.bedside.pressure import SimulatedPressureMat
    from taskcentric.models import human

    out = {}
    person = human.load_person("male_50th")
    for deg in (0, 45):
        mat = SimulatedPressureMat(person, head_rest=math.radians(deg), seed=seed)
        mat.read(0.0)
        t = np.empty(n)
        cpu = np.empty(n)
        for k in range(n):
            t0, c0 = time.perf_counter(), time.thread_time()
            mat.reading((k + 1) / mat.rate_hz)
            t[k] = (time.perf_counter() - t0) * 1e3
            cpu[k] = (time.thread_time() - c0) * 1e3
        out[f"head_rest_{deg}deg"] = {"frames": n, "median_ms": float(np.median(t)),
                                      "mean_ms": float(t.mean()),
                                      "p95_ms": float(np.percentile(t, 95)),
                                      "cpu_median_ms": float(np.median(cpu))}
    return out


def pooled_summary(run) -> dict:
    """Every estimator's errors over all people and images."""
    pooled = {r.estimator: r.as_dict() for r in run.rows(pooled=True) if r.person == "all"}
    for name in run.estimators:
        err = np.concatenate([run.errors[p, name] for p in run.people])
        sec = np.concatenate([run.seconds[p, name] for p in run.people]) * 1e3
        yaw = np.degrees(np.abs(err[:, 3]))
        pooled[name].update({
            "error_y_max_cm": float(np.nanmax(np.abs(err[:, 1])) * 100),
            "error_x_signed_mean_cm": float(np.nanmean(err[:, 0]) * 100),
            "error_yaw_mean_deg": float(np.nanmean(yaw)) if np.isfinite(yaw).any() else None,
            "error_y_forehead_mean_cm": float(np.nanmean(np.abs(err[:, 4])) * 100),
            "error_y_forehead_std_cm": float(np.nanstd(np.abs(err[:, 4])) * 100),
            "ms_per_image_median": float(np.median(sec)),
            "ms_per_image_p95": float(np.percentile(sec, 95)),
        })
    return pooled


def print_table(title: str, pooled: dict) -> None:
    print(title)
    print(f"  {'estimator':24s} {'|dy| cm':>14s} {'|dx| cm':>8s} {'3-D cm':>8s} "
          f"{'yaw deg':>8s} {'|dy| fh':>8s} {'ms/img':>7s}")
    for name, r in pooled.items():
        yaw = r["error_yaw_mean_deg"]
        print(f"  {name:24s} {r['error_y_mean_cm']:6.2f} +- {r['error_y_std_cm']:4.2f} "
              f"{r['error_x_mean_cm']:8.2f} {r['error_3d_mean_cm']:8.2f} "
              f"{'-' if yaw is None else f'{yaw:.2f}':>8s} "
              f"{r['error_y_forehead_mean_cm']:8.2f} {r['ms_per_image']:7.3f}")


def sensitivity(people, images: int, seed: int) -> dict:
    """The same people under harder conditions (fewer images): a noisier, blurrier mat;
    restless people; a body model that does not know the person's size."""
    from taskcentric.bedside.estimation import run_head_estimation
    from taskcentric.bedside.pressure import KPA_PER_MMHG, PoseVariation, SensorModel
    from taskcentric.models import human

    est = ("cop", "body_fit", "body_fit_moments_head")
    scenarios = {
        "harsh_sensor": dict(sensor=SensorModel(blur_sigma=0.8, gain_sigma=0.15,
                                                read_sigma=0.05, noise_kpa=0.15,
                                                dead_band_kpa=3 * KPA_PER_MMHG)),
        "restless": dict(variation=PoseVariation(
            yaw_sigma=math.radians(8), shoulder_abduction_range=(0.0, math.radians(45)),
            hip_abduction_range=(0.0, math.radians(20)), neck_rotation_sigma=math.radians(20),
            shift_sigma=0.01, image_neck_rotation_sigma=math.radians(8))),
        "model_50th_percentile": dict(models=lambda p: human.default_profile(p.sex)),
    }
    out = {}
    for name, kw in scenarios.items():
        run = run_head_estimation(people, images, seed, est, **kw)
        out[name] = pooled_summary(run)
        print_table(f"{name} ({len(people)} people x {images} images)", out[name])
    return out


def example_png(people, seed: int, path: Path, k: int = 5) -> None:
    """Person ``k``'s last evaluated frame of the run, both estimators' streamed
    estimates on it (as the dissertation's Fig. 3.5)."""
    from taskcentric.bedside.estimation import ESTIMATORS, MEDIAN_WINDOW, known_model
    from taskcentric.bedside.figures import plot_pressure_image
    from taskcentric.bedside.pressure import PoseVariation, SimulatedPressureMat

    person = people[k]
    variation = PoseVariation()
    pose = variation.session_pose(np.random.default_rng([seed, k]))
    mat = SimulatedPressureMat(person, pose=pose, variation=variation, seed=seed * 1000 + k)
    readings = mat.readings(MEDIAN_WINDOW + 1)
    ests = [ESTIMATORS[n](known_model(person)) for n in ("cop", "body_fit")]
    last = [[e.update(r.image) for e in ests] for r in readings][-1]
    r = readings[-1]
    b = person.body
    plot_pressure_image(r.image, path, true_head=r.truth.head, estimates=last,
                        title=f"simulated {person.sex}, {b.stature:.2f} m, {b.mass:.0f} kg, "
                              f"t = {r.image.time:.1f} s")


def main(argv: list[str] | None = None) -> int:
    from taskcentric.bedside.estimation import run_head_estimation, study_people

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=50)
    ap.add_argument("--sensitivity-images", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default="docs/benchmarks/head_estimation.json")
    ap.add_argument("--png", default="docs/benchmarks/head_estimation.png",
                    help="an example image with the true and estimated heads ('' for none)")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    people = study_people()
    run = run_head_estimation(people, a.images, a.seed, ESTIMATORS)
    wall = time.perf_counter() - t0
    pooled = pooled_summary(run)
    print_table(f"{len(people)} people x {a.images} images, seed {a.seed} ({wall:.1f} s)",
                pooled)
    print(f"  dissertation (real people): |dy| {DISSERTATION['error_y_mean_cm']:.2f} +- "
          f"{DISSERTATION['error_y_std_cm']:.2f} cm   (|dy| fh: from the forehead)")
    sens = sensitivity(people, a.sensitivity_images, a.seed) if a.sensitivity_images else {}
    synth = synthesis_times(100, a.seed)
    out = {
        "version": __version__,
        "command": " ".join(sys.argv),
        "seed": a.seed,
        "settings": run.settings,
        "people": [{"name": p.name, "sex": p.sex, "stature_m": p.body.stature,
                    "mass_kg": p.body.mass} for p in people],
        "dissertation": DISSERTATION,
        "targets": TARGETS,
        "pooled": pooled,
        "rows": [r.as_dict() for r in run.rows()],
        "sensitivity": sens,
        "synthesis": synth,
        "wall_s": wall,
        **machine(load0),
    }
    for k, v in synth.items():
        print(f"mat synthesis, {k}: median {v['median_ms']:.2f} ms (cpu {v['cpu_median_ms']:.2f}"
              f" ms), p95 {v['p95_ms']:.2f} ms")
    print(load_line(load0))
    if a.png:
        example_png(people, a.seed, Path(a.png))
        print(f"wrote {a.png}")
    if a.json:
        write_json(a.json, out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
