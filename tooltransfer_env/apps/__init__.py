"""Applications on top of the benchmark: the browser teacher (``tooltransfer-teach``)."""
