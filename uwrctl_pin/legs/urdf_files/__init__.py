"""URDFs shipped with uwrctl_pin (the paper leg and a 3-link crab leg)."""
