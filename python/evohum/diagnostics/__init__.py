"""Diagnostics: simulation speed against MuJoCo (:mod:`.bench`), what a physics
setting changes (:mod:`.accuracy`), and what a behaviour asks of the motors
(:mod:`.torques`)."""
