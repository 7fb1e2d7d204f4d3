"""Studies: one module per question, run as ``python -m studies NAME``."""
