# framegraph-bench: Google Benchmark program; tf2 comparisons when libtf2-dev is present.
