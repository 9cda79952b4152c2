"""Stereo ball detection, triangulation and the ball observer."""
