# VAMP's RRT-Connect and simplification on problems copac sends, one JSON
# object a line on stdin; one JSON result a line on stdout. Run by
# `copac bench motion --compare-vamp` as `python -c <this file>`.
# Settings and environment are VAMP's own evaluator's (scripts/evaluate_mbm.py):
# configure_robot_and_planner_with_kwargs defaults, a Halton sampler reset per
# problem, and problem_dict_to_vamp (which turns the `box` set's cylinders
# into boxes).
import json
import sys

try:
    import importlib.metadata as metadata
    import vamp
    from vamp.transformations import euler_from_matrix, quaternion_matrix
except Exception as e:  # noqa: BLE001 - reported to copac as data
    print(json.dumps({"error": f"cannot import vamp: {e}"}), flush=True)
    sys.exit(3)

robot = "panda"
module, planner, plan_settings, simplify_settings = vamp.configure_robot_and_planner_with_kwargs(
    robot, "rrtc"
)
sampler = module.halton()
print(json.dumps({"vamp_version": metadata.version("vamp-planner")}), flush=True)

for line in sys.stdin:
    if not line.strip():
        continue
    p = json.loads(line)
    data = {"problem": p["set"], "sphere": p["sphere"], "cylinder": [], "box": []}
    for kind in ("cylinder", "box"):
        for o in p[kind]:
            o = dict(o)
            o["orientation_euler_xyz"] = list(euler_from_matrix(quaternion_matrix(o.pop("quat_xyzw"))))
            data[kind].append(o)
    env = vamp.problem_dict_to_vamp(data)
    sampler.reset()
    result = planner(p["start"], [p["goal"]], env, plan_settings, sampler)
    out = {"name": p["name"], "solved": bool(result.solved), "planning_ns": int(result.nanoseconds)}
    if result.solved:
        simple = module.simplify(result.path, env, simplify_settings, sampler)
        out["simplify_ns"] = int(simple.nanoseconds)
        out["path"] = [[float(v) for v in q] for q in simple.path.numpy()]
    print(json.dumps(out), flush=True)
