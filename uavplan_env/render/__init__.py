"""Pictures of scenarios and paths.

* :mod:`.static` -- matplotlib (Agg) pictures, GIF animations of a fleet on the shared clock.
* :mod:`.html` -- an interactive plotly page (extra ``viz``; import ``uavplan_env.render.html``).
"""

from __future__ import annotations

from uavplan_env.render import static
from uavplan_env.render.static import *  # noqa: F403  (the public names: static.__all__)

__all__ = list(static.__all__)
