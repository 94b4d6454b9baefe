"""Baselines and evaluations against which TOC is compared (dissertation Section 2.4)."""
