"""Experiments: the paper's reproduction, the alpha sweep, the extended comparison and its scenarios."""
