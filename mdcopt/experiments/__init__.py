"""The paper's experiments (``reproduce``), gap analysis on any instances (``bench``),
and their results as DataFrames (:func:`read_results`, :func:`results_frame`)."""

from mdcopt.experiments.frames import read_results, results_frame

__all__ = ["read_results", "results_frame"]
