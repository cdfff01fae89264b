"""Ground contact's cost: the standing go1 FMU's real-time factor in FMPy co-simulation at a 1 ms
communication step (joints held by a PD posture controller through the FMU's inputs, a loop over
doStep), and the contact forces' cost against forward dynamics in the generated C (the
``_prepared`` functions the FMU calls, parameters prepared once; gcc -O2, one program,
interleaved, medians).

    python bench/contact.py [--seconds 5] [--runs 5]
"""
from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import fmugen

URDF = Path(__file__).parents[1] / "tests" / "data" / "go1.urdf"
POSE = {f"{leg}_{j}_joint": v for leg in ("FL", "FR", "RL", "RR") for j, v in (("hip", 0.0), ("thigh", 0.8),
                                                                                 ("calf", -1.6))}
DRIVER = r"""
#include <stdio.h>
#include <time.h>
#include "go1_dynamics.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(void) {
    double p[GO1_NP], q[GO1_NQ] = {0}, v[GO1_NV] = {0}, u[GO1_NU] = {0}, a[GO1_NV], f[12], sink = 0;
    int r, k, n = 20000;
    go1_prepared w;
    go1_default_parameters(p);
    go1_prepare(p, &w);  /* once, as the FMU does per change of the parameters */
    q[2] = 0.3; q[6] = 1.0;
    for (k = 0; k < GO1_NV; k++) v[k] = 0.01 * k;
    for (r = 0; r < %(runs)d; r++) {
        double t0 = now();
        for (k = 0; k < n; k++) { q[2] = 0.27 + 1e-7 * (k & 7); go1_forward_dynamics_prepared(&w, q, v, u, a); sink += a[2]; }
        double t1 = now();
        for (k = 0; k < n; k++) { q[2] = 0.27 + 1e-7 * (k & 7); go1_contact_forces_prepared(&w, q, v, f); sink += f[2]; }
        double t2 = now();
        printf("%%.6g %%.6g\n", (t1 - t0) / n * 1e6, (t2 - t1) / n * 1e6);
    }
    fprintf(stderr, "%%g\n", sink);
    return 0;
}
"""


def standing(fmu: Path, seconds: float, z0: float) -> tuple[float, float]:
    """Wall time per simulated second of the PD-held go1 and its final base height."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    ref = list(POSE.values())
    joints = [vr[f"q[{8 + k}]"] for k in range(12)]
    rates = [vr[f"qd[{7 + k}]"] for k in range(12)]
    torques = [vr[f"u[{7 + k}]"] for k in range(12)]
    slave.setReal([vr["q[3]"], *joints], [z0, *ref])
    slave.exitInitializationMode()
    h, t, start = 1e-3, 0.0, time.perf_counter()
    for _ in range(int(round(seconds / h))):
        x = np.array(slave.getReal(joints + rates))
        slave.setReal(torques, list(40.0 * (np.array(ref) - x[:12]) - 1.0 * x[12:]))
        slave.doStep(t, h)
        t += h
    wall = time.perf_counter() - start
    z = slave.getReal([vr["q[3]"]])[0]
    slave.terminate()
    slave.freeInstance()
    return wall / seconds, z


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        locked = fmugen.load_model(URDF, floating_base=True, contacts="collision-spheres", lock=POSE)
        z0 = float(fmugen.compile_library(locked, folder / "locked").contact_penetration([0, 0, 0, 0, 0, 0, 1]).max())
        dyn = fmugen.derive(fmugen.load_model(URDF, floating_base=True, contacts="collision-spheres"))
        fmu = fmugen.build_fmu(dyn, folder / "go1.fmu")
        fmugen.write_c(dyn, folder / "c")
    (folder / "c" / "main.c").write_text(DRIVER % {"runs": args.runs})
    sources = [str(p) for p in sorted((folder / "c").glob("*.c"))]
    subprocess.run(["gcc", "-O2", "-o", str(folder / "bench"), *sources, "-lm"], check=True)
    rows = [tuple(map(float, line.split())) for line in
            subprocess.run([str(folder / "bench")], check=True, capture_output=True, text=True).stdout.split("\n") if line]
    fd, cf = np.median([r[0] for r in rows]), np.median([r[1] for r in rows])
    per_second, z = standing(fmu, args.seconds, z0 + 0.001)
    print(f"go1 standing (PD, FMPy CS, dopri5 defaults, 1 ms step): {per_second:.3f} s wall per simulated s "
          f"(real-time factor {1 / per_second:.2f}); base height after {args.seconds:g} s: {z:.4f} m")
    print(f"go1 C, gcc -O2, medians of {args.runs}: forward dynamics with contacts {fd:.3f} us, "
          f"contact_forces {cf:.3f} us, ratio {cf / fd:.2f}")


if __name__ == "__main__":
    main()
