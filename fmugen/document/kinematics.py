"""The frame kinematics an FMU carries, as data: the joint tree at the default parameter values,
and the link frames' poses computed from it for any trajectory of q.

Input: a :class:`~fmugen.derive.Dynamics` (to write) or that data and samples of q (to pose).
Output: a JSON-able dict (``documentation/kinematics.json`` in every FMU), and origins and
rotations of the link frames.

Why data and not code: an FMU's outputs are q, qd and the energies, not frame poses, and its
binary computes no kinematics; the animation of a simulation (``fmugen simulate --animate``)
needs the link frames. The joint tree is a few numbers per link (a fixed transform, the joint's
kind, its coordinate), so the animation poses the frames itself, with nothing compiled and no
model file. The geometry is that of the parameters' default values: a length tuned by a start
value is not seen by it.
"""
from __future__ import annotations

import numpy as np

from ..derive import Dynamics

FORMAT = "fmugen-kinematics-1"


def kinematics(dyn: Dynamics) -> dict:
    """The joint tree of ``dyn`` at its default parameter values, as plain numbers (empty
    ``links`` for a free Lagrangian model, which has no frames)."""
    from ..derive import joint_tree
    from ..derive.lagrange import parameter_values

    model = dyn.model
    links = []
    values = parameter_values(model)
    if model.links:
        for j in joint_tree(model, values):
            links.append({
                "name": j.name, "kind": j.kind, "parent": j.parent, "coordinate": j.coordinate,
                "multiplier": float(j.multiplier), "offset": float(j.joint_offset),
                "rotation": [[float(v) for v in row] for row in j.fixed.rotation.tolist()],
                "translation": [float(v) for v in j.fixed.translation],
                "to_link": {"rotation": [[float(v) for v in row] for row in j.to_link.rotation.tolist()],
                            "translation": [float(v) for v in j.to_link.translation]},
            })
    frames = []
    for f in model.kinematic_frames() if model.links else ():
        pose = f.pose
        frames.append({"name": f.name, "link": f.link,
                       "rotation": [[float(sp_value(v, values)) for v in row] for row in pose.rotation.tolist()],
                       "translation": [float(sp_value(v, values)) for v in pose.translation]})
    found = {"format": FORMAT, "model": model.name, "coordinates": list(model.joint_names), "links": links,
             "frames": frames}
    if model.floating_base is not None:  # (only then: a fixed base's file stays as it was)
        # q then starts with the base's position and quaternion x y z w (derive/free_flyer.py),
        # and the poses here are in the base's frame
        found["floating_base"] = {"name": model.floating_base.name, "nq": 7}
    return found


def base_pose(base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A floating base's world pose from its seven configuration entries (m, 7): the position and
    the quaternion x y z w (normalised here): origins (m, 3) and rotations (m, 3, 3)."""
    base = np.atleast_2d(np.asarray(base, dtype=float))
    quat = base[:, 3:7] / np.linalg.norm(base[:, 3:7], axis=1, keepdims=True)
    x, y, z, w = quat.T
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1)], axis=1)
    return base[:, :3], R


def sp_value(v, values: dict) -> float:
    """A SymPy number or an expression of the parameters, at their values."""
    return float(v.xreplace(values)) if hasattr(v, "xreplace") else float(v)


def frame_poses(kin: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The named kinematic frames (the C library's frames: every link's, then the force points)
    at each row of ``q``: origins (m, frames, 3) and rotations (m, frames, 3, 3)."""
    origins, rotations = link_poses(kin, q)
    m = origins.shape[0]
    out_p, out_R = np.zeros((m, len(kin["frames"]), 3)), np.zeros((m, len(kin["frames"]), 3, 3))
    for k, f in enumerate(kin["frames"]):
        R0, p0 = np.array(f["rotation"]), np.array(f["translation"])
        if f["link"] < 0:
            out_R[:, k], out_p[:, k] = R0, p0
        else:
            R, p = rotations[:, f["link"]], origins[:, f["link"]]
            out_R[:, k], out_p[:, k] = R @ R0, p + np.einsum("mij,j->mi", R, p0)
    return out_p, out_R


def skeleton(kin: dict) -> list[tuple[int, int]]:
    """The segments a robot is drawn with, between the points base (0), link frames (1 ...) and
    named frames (after the links): each link's frame to its parent's, each named frame to its
    link's."""
    count = len(kin["links"])
    segments = [(1 + link["parent"] if link["parent"] >= 0 else 0, 1 + k) for k, link in enumerate(kin["links"])]
    return segments + [(1 + f["link"] if f["link"] >= 0 else 0, 1 + count + k) for k, f in enumerate(kin["frames"])]


def link_poses(kin: dict, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The link frames at each row of ``q`` (shape (m, n)): origins (m, links, 3) and rotations
    (m, links, 3, 3) in the base frame."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    m, count = q.shape[0], len(kin["links"])
    origins, rotations = np.zeros((m, count, 3)), np.zeros((m, count, 3, 3))
    joint_R, joint_p = [], []
    for k, link in enumerate(kin["links"]):
        R0, p0 = np.array(link["rotation"]), np.array(link["translation"])
        if link["parent"] >= 0:
            Rp, pp = joint_R[link["parent"]], joint_p[link["parent"]]
            R, p = Rp @ R0, pp + np.einsum("mij,j->mi", Rp, p0)
        else:
            R, p = np.broadcast_to(R0, (m, 3, 3)), np.broadcast_to(p0, (m, 3))
        x = link["multiplier"] * q[:, link["coordinate"]] + link["offset"]
        if link["kind"] == "revolute":
            c, s = np.cos(x), np.sin(x)
            Rz = np.zeros((m, 3, 3))
            Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1
            R = R @ Rz
        else:
            p = p + R[:, :, 2] * x[:, None]
        joint_R.append(R)
        joint_p.append(p)
        T = link["to_link"]
        rotations[:, k] = R @ np.array(T["rotation"])
        origins[:, k] = p + np.einsum("mij,j->mi", R, np.array(T["translation"]))
    return origins, rotations
