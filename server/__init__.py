"""The Taskstack application: CLI now; simulation, control loop, API and scene to come."""
