"""Evaluation: the paper's protocol (success on the seen and unseen bottles), its statistics and tables."""
