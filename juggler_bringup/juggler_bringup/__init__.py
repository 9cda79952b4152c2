"""Launcher, MCAP recorder, bag replay and run analysis for the Juggler graph."""
