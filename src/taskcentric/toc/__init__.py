"""Task-centric optimization (TOC): scoring, CMA-ES search, offline sweep, online lookup."""
