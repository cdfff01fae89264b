"""Animations of a simulated robot: one self-contained HTML file (inline SVG, three views, play,
pause, a time slider), a GIF or an MP4 (with ffmpeg), from the frame poses of a simulated trajectory.

Input: an FMU's ``documentation/kinematics.json`` (:mod:`fmugen.document.kinematics`), the
recorded times and q. Output: the file. The robot is drawn as segments between frame origins:
each link's frame to its parent's (the base at the origin), each named frame to its link's.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import FmugenError

#: At most this many frames are drawn (evenly spaced rows of the run): a 10 s run at 60 per second.
FRAMES = 600
#: The three views: name, the base axis drawn to the right and the one drawn upwards.
VIEWS = (("front", 0, 2), ("side", 1, 2), ("top", 0, 1))
ANIMATION_SUFFIXES = (".html", ".gif", ".mp4")


def read_kinematics(fmu_path: str | Path) -> dict:
    """The ``documentation/kinematics.json`` of an FMU built by fmugen."""
    import zipfile

    try:
        with zipfile.ZipFile(fmu_path) as z:
            kin = json.loads(z.read("documentation/kinematics.json"))
    except (KeyError, ValueError, OSError, zipfile.BadZipFile) as exc:
        raise FmugenError(f"{fmu_path}: documentation/kinematics.json: cannot be read ({exc}); --animate needs "
                          "an FMU built by this fmugen") from None
    if not kin.get("links"):
        raise FmugenError(f"{fmu_path}: documentation/kinematics.json: the model has no links to draw "
                          "(a free Lagrangian model)")
    return kin


def scene(kin: dict, times: np.ndarray, q: np.ndarray, forces: dict[str, np.ndarray] | None = None) -> dict:
    """The drawn points over time (base, link frames, named frames), the segments between them
    and the view bounds; at most :data:`FRAMES` evenly spaced samples.

    A floating base's q starts with its position and quaternion (``kin["floating_base"]``): the
    points are then moved into the world by the base's pose, and the scene has the ground plane
    z = 0. ``forces``: a contact point's name (a named frame) mapped to its force in the world
    (m, 3), drawn as an arrow from that point (:func:`contact_forces`)."""
    from ..document.kinematics import base_pose, frame_poses, link_poses, skeleton

    forces = {name: np.asarray(f, float) for name, f in (forces or {}).items()}
    if len(times) > FRAMES:
        pick = np.unique(np.linspace(0, len(times) - 1, FRAMES).round().astype(int))
        times, q = times[pick], q[pick]
        forces = {name: f[pick] for name, f in forces.items()}
    floating = kin.get("floating_base")
    joints = q[:, floating["nq"]:] if floating else q
    links, _ = link_poses(kin, joints)
    frames, _ = frame_poses(kin, joints)
    m = links.shape[0]
    points = np.concatenate([np.zeros((m, 1, 3)), links, frames], axis=1)
    if floating:
        origin, R = base_pose(q[:, :floating["nq"]])
        points = origin[:, None, :] + np.einsum("mij,mpj->mpi", R, points)
    segments = skeleton(kin)
    names = ["base"] + [link["name"] for link in kin["links"]] + [f["name"] for f in kin["frames"]]
    arrows, tips = _arrows(names, points, forces)
    every = np.concatenate([points.reshape(-1, 3)] + tips + ([np.zeros((1, 3))] if floating else []))
    lo, hi = every.min(axis=0), every.max(axis=0)
    if floating:  # the ground as deep as it is wide: it reads as a floor, not a line at the edge
        lo[2] = min(lo[2], 0.0)
    pad = 0.1 * max(float(np.max(hi - lo)), 1e-3)
    found = {"model": kin["model"], "times": [round(float(t), 6) for t in times],
             "points": np.round(points, 5).tolist(), "segments": segments, "names": names,
             "lower": (lo - pad).tolist(), "upper": (hi + pad).tolist(),
             "views": [{"name": n, "right": r, "up": u} for n, r, u in VIEWS],
             "effector": len(names) - 1 - len(kin["frames"]) + _effector(kin)}
    if floating:
        found["ground"] = 0.0
    if arrows:
        found["arrows"] = arrows
    return found


def _arrows(names: list[str], points: np.ndarray, forces: dict[str, np.ndarray]) -> tuple[list[dict], list]:
    """The contact forces as arrows from their points, one length scale for all (the largest
    force a fifth of the robot's size); a force whose point is not drawn is left out."""
    drawn = {name: k for k, name in enumerate(names)}
    known = [(name, f) for name, f in sorted(forces.items()) if name in drawn and f.size]
    if not known:
        return [], []
    size = float(np.max(np.ptp(points.reshape(-1, 3), axis=0))) or 1.0
    largest = max(float(np.max(np.linalg.norm(f, axis=1))) for _, f in known) or 1.0
    scale = 0.2 * size / largest
    arrows, tips = [], []
    for name, f in known:
        at = drawn[name]
        arrows.append({"name": name, "at": at, "scale": scale, "force": np.round(f, 5).tolist()})
        tips.append(points[:, at] + scale * f)
    return arrows, tips


def contact_forces(columns: tuple[str, ...], table: np.ndarray) -> dict[str, np.ndarray]:
    """The recorded ``contact.<point>.force[1..3]`` outputs of a run, by point (m, 3)."""
    import re

    found = {}
    for name in columns:
        hit = re.fullmatch(r"contact\.(.+)\.force\[1\]", name)
        wanted = [f"contact.{hit.group(1)}.force[{k}]" for k in (1, 2, 3)] if hit else []
        if wanted and all(w in columns for w in wanted):
            found[hit.group(1)] = table[:, [columns.index(w) for w in wanted]]
    return found


def check_writer(path: Path) -> None:
    """Refuse an ``.mp4`` animation up front when ffmpeg (matplotlib's writer for it) is missing."""
    import shutil

    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise FmugenError(f"{path}: animate_file: an .mp4 animation needs ffmpeg, which is not on the PATH "
                          "(install it, e.g. the Debian package ffmpeg, or write .html or .gif)")


def _effector(kin: dict) -> int:
    """The index among the named frames drawn as the end effector: the last frame of the last
    link (a TCP frame where the URDF has one)."""
    last = len(kin["links"]) - 1
    mine = [k for k, f in enumerate(kin["frames"]) if f["link"] == last] or [len(kin["frames"]) - 1]
    return mine[-1] + 1


def animation_rows(path: Path, kin: dict, columns: tuple[str, ...], rows: list[tuple]) -> Path:
    """:func:`write_animation` of a run's recorded rows (``time`` and ``q[1]`` ... columns)."""
    index = {n: i for i, n in enumerate(columns)}
    base = kin["floating_base"]["nq"] if kin.get("floating_base") else 0
    wanted = [index[f"q[{k + 1}]"] for k in range(base + len(kin["coordinates"]))]
    table = np.array(rows, dtype=float)
    return write_animation(path, kin, table[:, 0], table[:, wanted], contact_forces(tuple(columns), table))


def write_animation(path: Path, kin: dict, times: np.ndarray, q: np.ndarray,
                    forces: dict[str, np.ndarray] | None = None) -> Path:
    """Write the animation (``.html``, ``.gif`` or ``.mp4``) of the run; atomically."""
    from ..files import write_atomic
    from ..resources import render

    data = scene(kin, np.asarray(times, float), np.asarray(q, float), forces)
    if path.suffix.lower() in (".gif", ".mp4"):
        return _movie(path, data)
    html = render("animation.html.j2", title=f"{data['model']}: simulation", scene=json.dumps(data).replace("</", "<\\/"))
    return write_atomic(path, lambda f: f.write(html.encode("utf-8")))


def _movie(path: Path, data: dict) -> Path:
    """The front view as a GIF (matplotlib's Pillow writer) or an MP4 (its ffmpeg writer), at
    most 10 frames a second for a GIF and 30 for an MP4; the ground and the contact forces as in
    the HTML."""
    import tempfile

    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    from ..files import write_atomic

    mp4 = path.suffix.lower() == ".mp4"
    fps = 30 if mp4 else 10
    points, times = np.array(data["points"]), np.array(data["times"])
    step = max(1, int(len(times) / max((times[-1] - times[0]) * fps, 1)))
    fig = Figure(figsize=(4, 4))
    ax = fig.add_subplot()
    ax.set_xlim(data["lower"][0], data["upper"][0])
    ax.set_ylim(data["lower"][2], data["upper"][2])
    ax.set_aspect("equal")
    if "ground" in data:
        ax.axhline(data["ground"], color="#7a6", linewidth=2)
    lines = [ax.plot([], [], "o-", color="#36c")[0] for _ in data["segments"]]
    arrows = [(a, ax.plot([], [], "-", color="#c80", linewidth=2)[0]) for a in data.get("arrows", [])]
    label = ax.set_title("")

    def draw(k: int):
        for line, (a, b) in zip(lines, data["segments"]):
            line.set_data([points[k, a, 0], points[k, b, 0]], [points[k, a, 2], points[k, b, 2]])
        for a, line in arrows:
            p, f = points[k, a["at"]], np.array(a["force"][k]) * a["scale"]
            line.set_data([p[0], p[0] + f[0]], [p[2], p[2] + f[2]])
        label.set_text(f"t = {times[k]:.2f} s")
        return lines

    frames = range(0, len(times), step)
    anim = FuncAnimation(fig, draw, frames=frames)
    with tempfile.TemporaryDirectory(prefix="fmugen-") as tmp:
        scratch = Path(tmp) / f"a{path.suffix.lower()}"
        anim.save(scratch, writer=FFMpegWriter(fps=fps) if mp4 else PillowWriter(fps=fps))
        content = scratch.read_bytes()
    return write_atomic(path, lambda f: f.write(content))
