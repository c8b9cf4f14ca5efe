"""The Taskstack application: the ``taskstack`` CLI, the simulation, the control loop, the REST
and WebSocket API, the 3-D scene and the built web page it serves."""
