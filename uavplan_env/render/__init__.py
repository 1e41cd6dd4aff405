"""Pictures of scenarios and paths.

* :mod:`.static` -- matplotlib (Agg) pictures, GIF animations of a fleet on the shared clock.
* :mod:`.html` -- an interactive plotly page (extra ``viz``; import ``uavplan_env.render.html``).
"""

from __future__ import annotations

from uavplan_env.render.static import (
    GIF_FPS,
    MAX_FRAMES,
    Animation,
    Renderer,
    animate_fleet,
    as_fleets,
    fleet_positions,
    render_rgb,
    render_top,
    save_png,
    terrain_mesh,
)

__all__ = [
    "Animation",
    "GIF_FPS",
    "MAX_FRAMES",
    "Renderer",
    "animate_fleet",
    "as_fleets",
    "fleet_positions",
    "render_rgb",
    "render_top",
    "save_png",
    "terrain_mesh",
]
