"""Task-centric optimization (TOC): scoring, CMA-ES search, offline sweep, online lookup."""

# draws of the error model that screen and refine toc_robust's candidates (the
# default method, taskcentric.toc.robust); here so the CLI reads it without
# importing MuJoCo
ROBUST_SAMPLES = 32
# the methods of `toc optimize`/`toc build` (the default first) and toc_robust's
# efforts (taskcentric.toc.robust.EFFORTS holds their chains)
TOC_METHODS = ("toc_robust", "toc")
EFFORT_NAMES = ("standard", "thorough")
