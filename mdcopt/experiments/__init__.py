"""Reproducing the paper's experiments (Section IV) with optimality gaps."""
