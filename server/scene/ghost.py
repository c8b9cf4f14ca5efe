"""The ghost robot in the scene: the second simulation drawn translucent over the first.

One translucent mesh per moving body (its geoms merged, as mjviser builds them), placed each
frame from the ghost's ``qpos`` (``mj_kinematics`` on a private ``MjData``). Only poses change
per frame, inside the scene's ``atomic()`` batch.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import viser
from mjviser.conversions import get_body_name, is_fixed_body, merge_geoms

GHOST_COLOR = (234, 88, 12)  # the page's colour of robot B (its plots' dashed orange)
GHOST_OPACITY = 0.55  # see-through, yet plain against the grey arm it overlaps


class Ghost:
    """Translucent bodies of ``model`` under ``/ghost`` (see the module docstring)."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._handles: list[tuple[int, Any]] = []
        by_body: dict[int, list[int]] = {}
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if model.geom_rgba[g, 3] > 0 and not is_fixed_body(model, b):
                by_body.setdefault(b, []).append(g)
        for b, geoms in by_body.items():
            mesh = merge_geoms(model, geoms)
            h = server.scene.add_mesh_simple(
                f"/ghost/{get_body_name(model, b)}", np.asarray(mesh.vertices, dtype=np.float32),
                np.asarray(mesh.faces, dtype=np.uint32), color=GHOST_COLOR,
                opacity=GHOST_OPACITY, cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
            self._handles.append((b, h))

    def update(self, qpos: np.ndarray) -> None:
        """Place every body at the ghost's configuration ``qpos`` (call inside atomic()); a
        ``qpos`` of another model (read just before a preset switch) is skipped."""
        if qpos.shape != self.data.qpos.shape:
            return
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        for b, h in self._handles:
            h.position = self.data.xpos[b]
            h.wxyz = self.data.xquat[b]

    def remove(self) -> None:
        for _, h in self._handles:
            h.remove()
        self._handles.clear()
