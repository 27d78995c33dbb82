"""Benchmark scripts (not tests): each prints its figures and can write them to docs/benchmarks.md."""
