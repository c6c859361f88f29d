"""Scenario TOML files shipped with uwrctl_pin (paper-4.1, paper-4.2, paper-4.3)."""
