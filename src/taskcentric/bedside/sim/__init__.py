"""Simulated devices of the bedside system on the MuJoCo scene."""
