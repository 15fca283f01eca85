"""Optimal-control problems built on the project's OCP machinery, one folder each."""
