"""Per-frame values of a Rerun recording buffered in Python lists and sent column-wise.

One ``rr.send_columns`` per entity per flush is ~20x cheaper than one ``rr.log`` per entity per
step. :class:`FrameColumns` holds what was captured since the last flush: poses and arrows (one
row per frame: reset or step), scalar rows (one per step) and the episode's trail, and
:meth:`FrameColumns.send` writes them to a recording stream and empties itself.
Times are the episode's own timeline (:attr:`FrameColumns.timeline`, simulation time since the
episode's reset [s]) and ``step`` (frame counter); positions world (x, y, z) [m].
"""

from __future__ import annotations

import numpy as np

from tailsitter.envs.viewers.flight_scene import rgb8

Vec3 = tuple[float, float, float]
TRAIL_WIDTH = 1.5
"""Trail radius over :func:`.flight_scene.line_radius`."""


class FrameColumns:
    """Buffered frames of one recording (see the module docstring); the trail is drawn with
    ``trail_radius`` [m]."""

    def __init__(self, trail_radius: float) -> None:
        self.trail_radius = float(trail_radius)
        self.trail: list[Vec3] = []
        self.trail_root = ""
        self.timeline = "episode 000"
        self.trail_chunks = 0
        self._last_pose: tuple[float, int] | None = None
        self.clear()

    def clear(self) -> None:
        """Forget what was captured since the last send (the trail's last point is kept)."""
        self.pose_times: list[float] = []
        self.pose_frames: list[int] = []
        self.translations: list[Vec3] = []
        self.quaternions: list[tuple[float, float, float, float]] = []
        self.arrows: dict[str, tuple[list, list]] = {}
        self.step_times: list[float] = []
        self.step_frames: list[int] = []
        self.scalars: dict[str, list[list[float]]] = {}
        self.head_times: list[float] = []
        self.head_frames: list[int] = []
        self.head_lengths: list[int] = []

    def __len__(self) -> int:
        """Frames captured since the last send."""
        return len(self.pose_times)

    # --- capture ------------------------------------------------------------------------

    def add_pose(self, t: float, frame: int, translation: Vec3, quaternion_xyzw) -> None:
        """One frame's aircraft pose at episode time ``t`` [s]: position [m], quaternion (x, y, z, w)."""
        self.pose_times.append(t)
        self.pose_frames.append(frame)
        self.translations.append(translation)
        self.quaternions.append(quaternion_xyzw)

    def add_arrows(self, entity: str, origins: list[Vec3], vectors: list[Vec3]) -> None:
        """This frame's arrows of ``entity`` (call once per entity per :meth:`add_pose`)."""
        o, v = self.arrows.setdefault(entity, ([], []))
        o.append(origins)
        v.append(vectors)

    def add_scalars(self, t: float, frame: int, rows: dict[str, list[float]]) -> None:
        """One step's values, plot group -> row (the same groups and widths every step)."""
        self.step_times.append(t)
        self.step_frames.append(frame)
        for group, row in rows.items():
            self.scalars.setdefault(group, []).append(row)

    def start_trail(self, root: str, timeline: str | None = None) -> None:
        """A new episode's trail under ``root`` (its ``head`` and ``chunkNNNN`` entities), its
        frames on ``timeline`` (default: unchanged)."""
        self.trail, self.trail_root, self.trail_chunks = [], root, 0
        if timeline is not None:
            self.timeline = timeline

    def add_trail_point(self, point: Vec3) -> None:
        """The aircraft's position [m] now, appended to the episode's trail."""
        self.trail.append(point)

    def add_trail_row(self, t: float, frame: int) -> None:
        """Show the trail's ``head`` as it is now, at time ``t``."""
        self.head_times.append(t)
        self.head_frames.append(frame)
        self.head_lengths.append(len(self.trail))

    # --- send ---------------------------------------------------------------------------

    def send(self, rec) -> None:
        """Write the buffered frames to ``rec`` (a ``rerun.RecordingStream``) and clear."""
        import rerun as rr

        if self.pose_times:
            self._last_pose = (self.pose_times[-1], self.pose_frames[-1])
            index = _index(rr, self.timeline, self.pose_times, self.pose_frames)
            rec.send_columns("world/aircraft", indexes=index, columns=rr.Transform3D.columns(
                translation=np.asarray(self.translations), quaternion=np.asarray(self.quaternions)))
            for entity, (origins, vectors) in self.arrows.items():
                lengths = [len(o) for o in origins]
                flat_o = [p for o in origins for p in o]
                flat_v = [p for v in vectors for p in v]
                rec.send_columns(entity, indexes=index, columns=rr.Arrows3D.columns(
                    origins=np.asarray(flat_o, dtype=float).reshape(-1, 3),
                    vectors=np.asarray(flat_v, dtype=float).reshape(-1, 3)).partition(lengths))
        if self.step_times:
            index = _index(rr, self.timeline, self.step_times, self.step_frames)
            for group, rows in self.scalars.items():
                width = len(rows[0])
                rec.send_columns(f"plots/{group}", indexes=index, columns=rr.Scalars.columns(
                    scalars=np.asarray(rows, dtype=np.float64).ravel()).partition(np.full(len(rows), width)))
        if self.head_times:
            # the trail since the last flush, as it grew, then closed into one chunk entity
            index = _index(rr, self.timeline, self.head_times, self.head_frames)
            rec.send_columns(f"{self.trail_root}/head", indexes=index, columns=rr.LineStrips3D.columns(
                strips=[self.trail[:n] for n in self.head_lengths]))
            if self._last_pose is not None:
                rec.reset_time()  # only this episode's timeline
                rec.set_time(self.timeline, duration=self._last_pose[0])
                rec.set_time("step", sequence=self._last_pose[1])
            rec.log(f"{self.trail_root}/chunk{self.trail_chunks:04d}",
                    rr.LineStrips3D([self.trail], colors=[rgb8("trail")], radii=[self.trail_radius]))
            self.trail_chunks += 1
            self.trail = self.trail[-1:]
        self.clear()


def _index(rr, timeline: str, times: list[float], frames: list[int]) -> list:
    return [rr.TimeColumn(timeline, duration=np.asarray(times)), rr.TimeColumn("step", sequence=np.asarray(frames))]
