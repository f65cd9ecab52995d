"""Draw the rerun viewer's layout of a deploy-network recording offline, from its data.

    python docs/recording_layout.py [RECORDING.rrd] [--station G2] [--out PNG]

Without a recording it deploys ``worlds/apollo14_ase.yaml`` into a temporary folder first.
Everything drawn is read back from the ``.rrd`` (:mod:`action_templates.recording.readback`),
written to ``docs/img/recording_layout.png`` by default, arranged as the recording's
blueprint arranges the viewer: the 3-D scene (the whole site,
and a close-up of the rover with the arm posed by composing the recorded transform tree,
at the middle of the station's insertion) above the log; the station's tab (its mast
camera view, spike depth, forces) above the tilts.
"""

from __future__ import annotations

import argparse
import io
import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
from matplotlib.figure import Figure

from action_templates.cli import main as cli
from action_templates.paths import PROJECT_ROOT, WORLDS_DIR
from action_templates.recording.readback import frames_at, read_columns, read_series, read_static

#: The rover's chassis box edges and its mast, in its base frame (worlds/rover.urdf), m.
_BOX = [(x, y, z) for x in (-0.75, 0.25) for y in (-0.42, 0.42) for z in (0.1, 0.25)]
ROVER_EDGES = [
    (a, b)
    for i, a in enumerate(_BOX)
    for b in _BOX[i + 1 :]
    if sum(p != q for p, q in zip(a, b, strict=True)) == 1
] + [((0.0, 0.4, 0.25), (0.0, 0.4, 1.25))]
MAST_CAMERA = (0.0, 0.4, 1.25)


def draw_scene(ax, path: Path, time_s: float, frames: dict, close: bool) -> None:
    """Draw the terrain, the route, the stations (as built once done) and the robots."""
    vertices = np.array(read_static(path, "Mesh3D:vertex_positions")["/world/terrain"])
    triangles = np.array(read_static(path, "Mesh3D:triangle_indices")["/world/terrain"])
    centre = frames["rover"][:3, 3]
    if close:  # only the terrain around the rover
        keep = np.all(np.abs(vertices[triangles][:, :, :2] - centre[:2]).max(axis=1) <= 1.3, 1)
        triangles = triangles[keep]
    ax.plot_trisurf(
        vertices[:, 0],
        vertices[:, 1],
        vertices[:, 2],
        triangles=triangles,
        color=(0.75, 0.72, 0.66),
        linewidth=0,
        alpha=0.6 if close else 0.9,
        shade=True,
    )
    statics = read_static(path, "LineStrips3D:strips")
    for entity, strips in statics.items():
        if entity.startswith("/world/route/") and not close:
            for strip in strips:
                line = np.array(strip)
                ax.plot(*line.T, color=(0.16, 0.47, 0.9), lw=1.2)
    planned = np.array(read_static(path, "Points3D:positions")["/world/planned"])
    ax.scatter(*planned.T, color="orange", s=18, depthshade=False, label="planned")
    built = read_columns(path, "Points3D:positions")
    lines = read_columns(path, "LineStrips3D:strips")
    for entity, rows in built.items():
        if entity.startswith("/world/as_built/") and rows["time_s"][0] <= time_s:
            ax.scatter(*np.array(rows["values"][0]).T, color="green", s=30, depthshade=False)
    for entity, rows in lines.items():
        if entity.startswith("/world/source_receiver/") and rows["time_s"][0] <= time_s:
            for strip in rows["values"][0]:
                ax.plot(*np.array(strip).T, color=(0.9, 0.24, 0.16), lw=0.8, alpha=0.6)
    rover = frames["rover"]
    for edge in ROVER_EDGES:  # the chassis (worlds/rover.urdf) and the mast to its camera
        points = (rover[:3, :3] @ np.array(edge).T).T + rover[:3, 3]
        ax.plot(*points.T, color="dimgray", lw=1.2)
    eye = rover[:3, :3] @ np.array(MAST_CAMERA) + rover[:3, 3]
    ax.scatter(*eye, color="navy", s=25 if close else 8, marker="s", depthshade=False)
    arm = np.array([frames[f"arm_{j}"][:3, 3] for j in range(8)])
    ax.plot(*arm.T, color=(0.98, 0.55, 0.12), lw=4 if close else 2, marker="o", ms=3)
    for name, pose in frames.items():
        if name.startswith("g"):
            tip = pose[:3, :3] @ np.array([0.0, 0.0, -0.110]) + pose[:3, 3]
            top = pose[:3, :3] @ np.array([0.0, 0.0, 0.030]) + pose[:3, 3]
            ax.plot(*np.array([tip, top]).T, color=(0.3, 0.3, 0.35), lw=3 if close else 1)
            ax.scatter(*pose[:3, 3], color=(0.95, 0.55, 0.1), s=25, depthshade=False)
    if close:
        ax.set_xlim(centre[0] - 1.2, centre[0] + 1.2)
        ax.set_ylim(centre[1] - 1.2, centre[1] + 1.2)
        ax.set_zlim(centre[2] - 0.4, centre[2] + 1.6)
        ax.set_box_aspect((2.4, 2.4, 2.0), zoom=1.15)
    else:
        ax.set_box_aspect((5, 1.0, 0.35), zoom=1.3)
        ax.set_zticks([])
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")


def figure(path: Path, station: str) -> Figure:
    """Return the picture of the viewer's layout for one station's tab."""
    series = read_series(path)
    depth_t = series[f"/insertion/{station}/depth/measured"][0]
    time_s = float(depth_t[len(depth_t) // 2])  # the middle of its insertion
    frames = frames_at(path, time_s)
    fig = Figure(figsize=(14, 8.5), layout="constrained")
    grid = fig.add_gridspec(6, 5)
    overview = fig.add_subplot(grid[0:2, 0:3], projection="3d")
    draw_scene(overview, path, time_s, frames, close=False)
    overview.view_init(elev=50, azim=-90)
    overview.set_title(f"site (/world) at sim_time {time_s:.1f} s", loc="left")
    close = fig.add_subplot(grid[2:5, 0:3], projection="3d")
    draw_scene(close, path, time_s, frames, close=True)
    close.view_init(elev=20, azim=-60)
    close.set_title(f"the same, at the rover: {station}'s spike going in", loc="left")
    log = fig.add_subplot(grid[5, 0:3])
    texts = read_columns(path, "TextLog:text")["/log"]
    shown = [(t, v) for t, v in zip(texts["time_s"], texts["values"], strict=True) if t <= time_s]
    log.axis("off")
    log.set_title("plan and steps (/log)", loc="left")
    for row, (t, text) in enumerate(shown[-5:]):
        log.text(0.0, 0.85 - 0.2 * row, f"{t:7.2f} s  {text}", family="monospace", fontsize=8)
    camera = fig.add_subplot(grid[0:2, 3:5])
    blob = read_columns(path, "EncodedImage:blob")[f"/world/mast_camera/{station}/image"]
    camera.imshow(mpimg.imread(io.BytesIO(bytes(blob["values"][0])), format="jpeg"))
    camera.axis("off")
    camera.set_title(f"{station}: mast camera (/world/mast_camera/{station})", loc="left")
    depth = fig.add_subplot(grid[2:4, 3:5])
    for kind in ("desired", "measured", "true"):
        t, v = series[f"/insertion/{station}/depth/{kind}"]
        depth.plot(t, 1000 * v, label=kind)
    depth.axvline(time_s, color="k", lw=0.8)
    depth.set_ylabel("spike depth (mm)")
    depth.legend(fontsize=8)
    depth.set_title(f"{station}: spike depth (/insertion/{station}/depth)", loc="left")
    force = fig.add_subplot(grid[4, 3:5], sharex=depth)
    for kind in ("soil", "feed_forward"):
        t, v = series[f"/insertion/{station}/force/{kind}"]
        force.plot(t, v, label=kind)
    force.set_ylabel("force (N)")
    force.legend(fontsize=8)
    force.set_title(f"{station}: forces (/insertion/{station}/force)", loc="left")
    tilt = fig.add_subplot(grid[5, 3:5])
    for entity, (t, v) in sorted(series.items()):
        if entity.startswith("/tilt/") and entity.endswith("imu_deg"):
            tilt.plot(t, v, "o", label=entity.split("/")[2])
    tilt.set_xlabel("sim_time (s)")
    tilt.set_ylabel("IMU tilt (°)")
    tilt.legend(fontsize=8, ncol=3)
    tilt.set_title("tilt after release (/tilt)", loc="left")
    return fig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", type=Path, nargs="?")
    parser.add_argument("--station", default="G2")
    parser.add_argument("--out", type=Path, default=PROJECT_ROOT / "docs/img/recording_layout.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        recording = args.recording
        if recording is None:
            out = Path(folder) / "apollo"
            cli(["deploy-network", str(WORLDS_DIR / "apollo14_ase.yaml"), "--out", str(out)])
            recording = out / "recording.rrd"
        figure(recording, args.station).savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
