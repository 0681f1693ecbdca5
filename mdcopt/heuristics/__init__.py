"""The paper's heuristics: SC-MDC-TA (Algorithms 1-3) and the CD-MDC-TA benchmark."""
