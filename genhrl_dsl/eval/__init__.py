"""Evaluation: zero-shot composition of a trained hierarchy, and what `genhrlc eval` writes."""
