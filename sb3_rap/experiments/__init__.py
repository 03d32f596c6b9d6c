"""Experiment tooling: configs, multi-seed runs (local or Ray), results, reports, plots, t-SNE.

See docs/experiments.md. Submodules import their heavy dependencies (Ray, rliable, scikit-learn,
matplotlib) only when used.
"""
