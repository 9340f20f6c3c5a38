"""Writes python_ros2.mcap with an implementation independent of copac:
the official `mcap` + `mcap-ros2-support` Python packages (pip install mcap
mcap-ros2-support). copac's tests read the committed .mcap; Python is only
needed to regenerate it.

Scene (base frame panda_link0, table top z = 0):
- a box 10 x 6 x 4 cm centred at (0.50, 0.06, 0.02): body label 1, top face
  label 2 (part box.top);
- a bar 20 x 3 x 1 cm centred at (0.50, -0.12, 0.005) along x: label 3
  (part stick.shaft; head at the +x end, farther from the robot).
Two cameras looking straight down, 160 x 120, fx = fy = 150:
- /camera/camera: at (0.50, 0, 0.60) via camera_link -> optical frame,
  rgb8 colour, 16UC1 depth (mm, 0 invalid);
- /cam2/camera: at (0.45, 0.05, 0.65), bgr8 colour, 32FC1 depth (m, NaN
  invalid), frame chain panda_link0 -> cam2_link -> cam2_optical.
Also /joint_states and the segmentation label table on /segmentation/labels.
"""
import json
import math
import struct
import sys

from mcap_ros2.writer import Writer

SEP = "=" * 80 + "\n"
HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
IMAGE = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
         "uint8 is_bigendian\nuint32 step\nuint8[] data\n" + SEP + HEADER + SEP + TIME)
INFO = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n" + SEP + HEADER + SEP + TIME + SEP +
        "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
        "uint32 width\nbool do_rectify\n")
TF = ("geometry_msgs/TransformStamped[] transforms\n" + SEP +
      "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
      "Transform transform\n" + SEP + HEADER + SEP + TIME + SEP +
      "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n" + SEP +
      "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n" + SEP +
      "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n")
JOINTS = ("std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
          "float64[] effort\n" + SEP + HEADER + SEP + TIME)
STRING = "string data\n"

W, H, F = 160, 120, 150.0
CX, CY = 79.5, 59.5
# Optical frame looking down: x_opt = -y_base, y_opt = -x_base, z_opt = -z_base.
DOWN = {"x": math.sqrt(0.5), "y": -math.sqrt(0.5), "z": 0.0, "w": 0.0}
BOXES = [  # (min corner, max corner, side label, top label, colour)
    ((0.45, 0.03, 0.0), (0.55, 0.09, 0.04), 1, 2, (200, 60, 40)),
    ((0.40, -0.135, 0.0), (0.60, -0.105, 0.01), 3, 3, (60, 140, 220)),
]


def render(eye):
    """Depth (m along the optical axis, None = table edge) and labels."""
    depth, labels, colour = [], [], []
    for v in range(H):
        for u in range(W):
            # Ray in the optical frame, then in the base frame.
            ox, oy = (u + 0.5 - CX) / F, (v + 0.5 - CY) / F
            d = (-oy, -ox, -1.0)
            best = (eye[2] / 1.0, 0, (150, 130, 100))  # table z = 0
            for lo, hi, side, top, col in BOXES:
                t0, t1, axis = -1e9, 1e9, -1
                for k in range(3):
                    if abs(d[k]) < 1e-12:
                        if not lo[k] <= eye[k] <= hi[k]:
                            t0, t1 = 1.0, 0.0
                        continue
                    a, b = (lo[k] - eye[k]) / d[k], (hi[k] - eye[k]) / d[k]
                    near, far = min(a, b), max(a, b)
                    if near > t0:
                        t0, axis = near, k
                    t1 = min(t1, far)
                if t0 <= t1 and 0 < t0 < best[0]:
                    best = (t0, top if axis == 2 else side, col)
            t, label, col = best
            depth.append(t)  # |d_z| = 1, so t is the optical depth
            labels.append(label)
            colour.append(col)
    return depth, labels, colour


def header(frame):
    return {"stamp": {"sec": 1700000000, "nanosec": 0}, "frame_id": frame}


def tf(parent, child, xyz, q):
    return {"header": header(parent), "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", xyz)), "rotation": q}}


def info(frame):
    return {"header": header(frame), "height": H, "width": W, "distortion_model": "plumb_bob",
            "d": [0.0] * 5, "k": [F, 0, CX, 0, F, CY, 0, 0, 1], "r": [1, 0, 0, 0, 1, 0, 0, 0, 1],
            "p": [F, 0, CX, 0, 0, F, CY, 0, 0, 0, 1, 0], "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}}


def image(frame, encoding, step, data):
    return {"header": header(frame), "height": H, "width": W, "encoding": encoding,
            "is_bigendian": 0, "step": step, "data": data}


def main(path):
    with open(path, "wb") as f:
        w = Writer(f)
        s_img, s_info = w.register_msgdef("sensor_msgs/msg/Image", IMAGE), w.register_msgdef("sensor_msgs/msg/CameraInfo", INFO)
        s_tf, s_js = w.register_msgdef("tf2_msgs/msg/TFMessage", TF), w.register_msgdef("sensor_msgs/msg/JointState", JOINTS)
        s_str = w.register_msgdef("std_msgs/msg/String", STRING)
        t = 1700000000 * 10**9
        w.write_message("/tf_static", s_tf, {"transforms": [
            tf("panda_link0", "camera_link", (0.5, 0.0, 0.6), {"x": 0, "y": 0, "z": 0, "w": 1}),
            tf("camera_link", "camera_color_optical_frame", (0, 0, 0), DOWN),
            tf("panda_link0", "cam2_link", (0.45, 0.05, 0.65), {"x": 0, "y": 0, "z": 0, "w": 1}),
            tf("cam2_link", "cam2_optical", (0, 0, 0), DOWN)]}, t, t)
        for prefix, frame, eye, colour_enc, depth_enc in [
                ("/camera/camera", "camera_color_optical_frame", (0.5, 0.0, 0.6), "rgb8", "16UC1"),
                ("/cam2/camera", "cam2_optical", (0.45, 0.05, 0.65), "bgr8", "32FC1")]:
            depth, labels, colour = render(eye)
            w.write_message(prefix + "/color/camera_info", s_info, info(frame), t, t)
            w.write_message(prefix + "/aligned_depth_to_color/camera_info", s_info, info(frame), t, t)
            px = [c if colour_enc == "rgb8" else c[::-1] for c in colour]
            w.write_message(prefix + "/color/image_raw", s_img,
                            image(frame, colour_enc, W * 3, bytes(b for c in px for b in c)), t, t)
            if depth_enc == "16UC1":
                data = b"".join(struct.pack("<H", int(round(z * 1000))) for z in depth)
                step = W * 2
            else:
                data = b"".join(struct.pack("<f", z) for z in depth)
                step = W * 4
            w.write_message(prefix + "/aligned_depth_to_color/image_raw", s_img, image(frame, depth_enc, step, data), t, t)
            w.write_message(prefix + "/segmentation/image_raw", s_img,
                            image(frame, "mono16", W * 2, b"".join(struct.pack("<H", l) for l in labels)), t, t)
        table = {"format": "copac.segmentation/1", "objects": [
            {"name": "box", "label": 1, "parts": [{"name": "top", "label": 2}]},
            {"name": "stick", "parts": [{"name": "shaft", "label": 3}]}]}
        w.write_message("/segmentation/labels", s_str, {"data": json.dumps(table)}, t, t)
        names = ["panda_joint%d" % i for i in range(1, 8)]
        q = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
        w.write_message("/joint_states", s_js, {"header": header(""), "name": names, "position": q,
                                                "velocity": [], "effort": []}, t, t)
        w.finish()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "python_ros2.mcap")
