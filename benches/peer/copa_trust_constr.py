#!/usr/bin/env python3
"""CoPa's own pose solver, as published, on copac's example scenes.

The peer copac replaces (REFERENCE §1.7): scipy.optimize.minimize with
method='trust-constr' over x = [qx, qy, qz, qw, tx, ty, tz], starting at the
identity, maxiter 10000, objective sum|loss| + 0.02·|x − identity|, and the
transform applied about the WORLD ORIGIN: T(p) = R(q)·p + t. The losses are
the paper's appendix table. For each task the script prints the wall time,
the iterations, the summed paper loss and the geometric errors (mm, deg) at
CoPa's answer; with --copac RESULT.json (copac's `--json` output for the same
task) it evaluates copac's pose with the same losses and metrics.

Usage: python3 benches/peer/copa_trust_constr.py TASK [--copac RESULT.json]
TASK is one of hammer_nail, press_button, flower_vase, spoon_cup.
Needs numpy, scipy, pyyaml; copac itself never runs Python.
"""
import json
import sys
import time

import numpy as np
import yaml
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation


def load_scene(stem):
    with open(f"examples/{stem}.yaml") as f:
        s = yaml.safe_load(f)
    parts = {}
    for o in s["objects"]:
        for p in o.get("parts", []):
            if "vector" in p:
                t, h = np.array(p["vector"]["tail"], float), np.array(p["vector"]["head"], float)
                parts[f"{o['name']}.{p['name']}"] = ("vector", t, h)
            else:
                c, n = np.array(p["surface"]["center"], float), np.array(p["surface"]["normal"], float)
                parts[f"{o['name']}.{p['name']}"] = ("surface", c, n / np.linalg.norm(n))
    tcp = s["robot"]["tcp"]
    rot = Rotation.from_euler("xyz", tcp["rpy_deg"], degrees=True)
    return parts, (np.array(tcp["position"], float), rot), s["held"]["object"]


def point(part):
    kind, a, b = part
    return b if kind == "vector" else a


def direction(part):
    kind, a, b = part
    if kind == "vector":
        d = b - a
        return d / np.linalg.norm(d)
    return b


def same_line_opposite(Va, pa, Vb, pb):
    return np.linalg.norm(np.cross(Va, Vb)) + np.linalg.norm(np.cross(pa - pb, Vb)) + np.linalg.norm(Va + Vb)


def along(pa, pc, Vb, x):
    return abs(np.dot(pa - pc, Vb) - x) + np.linalg.norm(np.cross(pa - pc, Vb))


def perpendicular_to_table(Va):
    return np.linalg.norm(np.cross(Va, np.array([0.0, 0.0, 1.0])))


def task(stem, parts):
    """The paper losses for the task, as a function of the moved geometry.
    Returns (loss(move_point, move_dir), metrics(move_point, move_dir))."""
    if stem == "hammer_nail":
        face, nail = parts["hammer.face"], parts["nail.head"]
        def loss(P, D):
            return same_line_opposite(D(direction(face)), P(point(face)), direction(nail), point(nail)) + \
                along(P(point(face)), point(nail), direction(nail), 0.05)
        def metrics(P, D):
            v = P(point(face)) - (point(nail) + 0.05 * direction(nail))
            ang = np.degrees(np.arccos(np.clip(np.dot(D(direction(face)), -direction(nail)), -1, 1)))
            return {"position_error_mm": 1e3 * np.linalg.norm(v), "angle_error_deg": ang}
    elif stem == "press_button":
        shaft, top = parts["stick.shaft"], parts["button.top"]
        def loss(P, D):
            return same_line_opposite(D(direction(shaft)), P(point(shaft)), direction(top), point(top)) + \
                along(P(point(shaft)), point(top), direction(top), 0.05)
        def metrics(P, D):
            v = P(point(shaft)) - (point(top) + 0.05 * direction(top))
            ang = np.degrees(np.arccos(np.clip(np.dot(D(direction(shaft)), -direction(top)), -1, 1)))
            return {"position_error_mm": 1e3 * np.linalg.norm(v), "angle_error_deg": ang}
    elif stem in ("flower_vase", "spoon_cup"):
        tool, target = (parts["flower.stem"], parts["vase.mouth"]) if stem == "flower_vase" else \
            (parts["spoon.handle"], parts["cup.rim"])
        def loss(P, D):
            return perpendicular_to_table(D(direction(tool))) + along(P(point(tool)), point(target), direction(target), 0.05)
        def metrics(P, D):
            v = P(point(tool)) - (point(target) + np.array([0, 0, 0.05]))
            tilt = np.degrees(np.arcsin(min(1.0, perpendicular_to_table(D(direction(tool))))))
            return {"position_error_mm": 1e3 * np.linalg.norm(v), "angle_error_deg": tilt}
    else:
        raise SystemExit(f"no paper losses for {stem}")
    return loss, metrics


def world_motion(x):
    q = np.asarray(x[:4], float)
    q = q / np.linalg.norm(q)
    R = Rotation.from_quat(q).as_matrix()
    t = np.asarray(x[4:], float)
    return (lambda p: R @ p + t), (lambda d: R @ d)


def main():
    stem = sys.argv[1]
    parts, (tcp_p, tcp_r), held = load_scene(stem)
    loss, metrics = task(stem, parts)
    identity = np.array([0, 0, 0, 1, 0, 0, 0], float)

    def objective(x):
        P, D = world_motion(x)
        return loss(P, D) + 0.02 * np.linalg.norm(x - identity)

    clock = time.perf_counter()
    res = minimize(objective, identity, method="trust-constr", options={"maxiter": 10000})
    seconds = time.perf_counter() - clock
    P, D = world_motion(res.x)
    out = {"task": stem, "peer": "scipy trust-constr (CoPa)", "time_us": seconds * 1e6, "iterations": int(res.nit),
           "paper_loss": float(loss(P, D)), **{k: float(v) for k, v in metrics(P, D).items()}, "message": res.message}
    print(json.dumps(out))
    if "--copac" in sys.argv:
        with open(sys.argv[sys.argv.index("--copac") + 1]) as f:
            result = json.load(f)
        pose = result["poses"][0]
        q = pose["tcp"]["quaternion_xyzw"]
        tcp_new = (np.array(pose["tcp"]["position_m"]), Rotation.from_quat(q))
        R = (tcp_new[1] * tcp_r.inv()).as_matrix()
        t = tcp_new[0] - R @ tcp_p
        Pc, Dc = (lambda p: R @ p + t), (lambda d: R @ d)
        print(json.dumps({"task": stem, "peer": "copac", "time_us": pose["time_us"], "iterations": pose["iterations"],
                          "paper_loss": float(loss(Pc, Dc)), **{k: float(v) for k, v in metrics(Pc, Dc).items()}}))


if __name__ == "__main__":
    main()
