"""Learners that map a correction matrix to a tool transform."""
