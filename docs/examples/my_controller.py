"""A user's controller for apfnav: "slide", a bug-style method in 30 lines.

Head straight for the goal; when the nearest detected point is closer than
``clearance`` metres, slide along the obstacle: keep the part of the goal direction that
does not run into the point, and push away from it the harder the closer it is.
"""

import numpy as np

from apfnav import Command


class Slide:
    def __init__(self, goal, clearance=2.0):
        self.goal = np.asarray(goal, dtype=float)
        self.clearance = float(clearance)

    def reset(self):
        pass  # no memory: every step depends on this step's detections only

    def step(self, position, detections, t, state=None):
        x = np.asarray(position, dtype=float)
        d = self.goal - x
        d /= max(np.linalg.norm(d), 1e-9)
        mode = "track"
        if detections is not None and len(detections):
            rel = np.asarray(detections, dtype=float) - x
            dist = np.linalg.norm(rel, axis=1)
            i = int(np.argmin(dist))
            if dist[i] < self.clearance:
                n = rel[i] / max(dist[i], 1e-9)         # towards the nearest point
                slide = d - max(d @ n, 0.0) * n        # d without its part into the point
                if np.linalg.norm(slide) < 1e-6:        # head-on: turn left, always
                    slide = np.zeros_like(x)
                    slide[:2] = -n[1], n[0]
                push = 1.0 - dist[i] / self.clearance  # 0 at `clearance`, 1 at contact
                d = slide / np.linalg.norm(slide) - push * n
                d /= max(np.linalg.norm(d), 1e-9)
                mode = "slide"
        return Command(d, mode, float("nan"), 0)


def slide(scenario, clearance=2.0):
    """Slide along the nearest obstacle (a bug-style method)."""
    return Slide(scenario.goal_position, clearance)


slide.color = "#2a9d8f"  # optional: line colour in figures
