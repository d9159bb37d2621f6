"""Benchmarks behind `emonav bench`: speed (`perf`); later issues add navigation and prediction."""
