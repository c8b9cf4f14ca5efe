"""The Viser 3D scene of ``taskstack serve`` (:class:`LiveScene`), drawn with ``mjviser``."""

from taskstack.server.scene.scene import SCENE_RATE, LiveScene

__all__ = ["SCENE_RATE", "LiveScene"]
