"""Benchmark grid, reports and performance benchmarks."""
