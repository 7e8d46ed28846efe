"""Evaluation stage: running policies on GentleDump and summarising the episodes."""
