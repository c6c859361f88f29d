"""Bundled robot walking scenarios (TOML): read by uwrctl_pin.scenario.robot_walk."""
