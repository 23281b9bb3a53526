"""The fitting benchmarks: accuracy, speed, the MERL-format proxy and the size sweep."""
