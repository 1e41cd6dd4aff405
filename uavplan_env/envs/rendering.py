"""Frames for ``render_mode="rgb_array"`` and a window for ``"human"``, via the model's renderer.

``human`` opens a matplotlib window only when matplotlib runs an interactive backend (a display
exists); on a headless machine (the Agg backend) it draws the frame and shows nothing, silently:
there is nowhere to show it, and it must not crash or warn in CI.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from matplotlib.image import AxesImage

    from uavplan_env.scenario import Scenario

RENDER_MODES = ["human", "rgb_array"]
RENDER_FPS = 4


def check_render_mode(render_mode: str | None) -> str | None:
    """Validate ``render_mode`` (None, "human" or "rgb_array")."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}")
    return render_mode


def frame(
    scenario: Scenario, waypoints: np.ndarray, positions: np.ndarray | None = None, active: np.ndarray | None = None
) -> np.ndarray:
    """uint8 ``(H, W, 3)`` 3-D picture of ``scenario`` with the B-spline paths through ``waypoints``
    ``(M, K, 3)`` and the UAVs drawn at ``positions`` ``(M, 3)`` (if given); with ``active`` ``(M,)``
    bool (``fleet_size``) only the flying UAVs are drawn, each in its own colour."""
    from uavplan_env import render

    if active is None or active.all():
        return render.render_rgb(scenario, paths=waypoints, positions=positions)
    lines = render.as_fleets(scenario, waypoints, None)[0].copy()  # (M, n_samples, 3) sampled paths
    lines[~active] = np.nan  # matplotlib draws nothing at NaN: the others keep their colours
    pos = None if positions is None else np.where(active[:, None], positions, np.nan)
    return render.render_rgb(scenario, paths=lines, positions=pos, smooth=False)


def interactive_backend() -> bool:
    """True when matplotlib's backend can open a window (False headless, e.g. with Agg)."""
    import matplotlib
    from matplotlib.backends import BackendFilter, backend_registry

    return matplotlib.get_backend().lower() in backend_registry.list_builtin(BackendFilter.INTERACTIVE)


class HumanViewer:
    """A matplotlib window showing the latest frame (callers skip it when headless)."""

    def __init__(self) -> None:
        self._fig: Figure | None = None
        self._image: AxesImage | None = None

    def show(self, rgb: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._fig is None or self._image is None or not plt.fignum_exists(self._fig.number):
            plt.ion()
            fig, ax = plt.subplots()
            ax.set_axis_off()
            self._fig, self._image = fig, ax.imshow(rgb)
        else:
            fig = self._fig
            self._image.set_data(rgb)
        fig.canvas.draw_idle()
        plt.pause(1.0 / RENDER_FPS)

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
            self._image = None


class EnvRenderer:
    """``render()`` for an env with ``render_mode`` None, "rgb_array" or "human".

    ``render(scenario, waypoints, positions)`` returns the frame for "rgb_array"; for "human" it
    shows the frame in a window (nothing when headless) and returns None; for None it returns None.
    The frame is only drawn when someone can see it.
    """

    def __init__(self, render_mode: str | None) -> None:
        self.mode = check_render_mode(render_mode)
        self._viewer: HumanViewer | None = None

    def render(
        self,
        scenario: Scenario,
        waypoints: np.ndarray,
        positions: np.ndarray | None = None,
        active: np.ndarray | None = None,
    ) -> np.ndarray | None:
        if self.mode is None or (self.mode == "human" and not interactive_backend()):
            return None
        rgb = frame(scenario, waypoints, positions, active)
        if self.mode == "rgb_array":
            return rgb
        if self._viewer is None:
            self._viewer = HumanViewer()
        self._viewer.show(rgb)
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
