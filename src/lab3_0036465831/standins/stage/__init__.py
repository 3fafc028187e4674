"""A stageros-compatible simulator: world files, the simulation, autopilot and teleop."""
