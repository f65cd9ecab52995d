"""Cartesian controllers on plain arrays (J, M, q, q̇, x); nothing here knows PyBullet."""

#: The controllers of the paper's experiment, by name, and the adaptive one beyond it.
CONTROLLER_NAMES = ("state_space", "impedance", "impedance_ff", "impedance_aff")
#: The controllers that take a soil model as their feed-forward.
FEED_FORWARD_CONTROLLERS = ("impedance_ff", "impedance_aff")
