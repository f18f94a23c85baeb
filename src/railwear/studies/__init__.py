"""The paper's numerical studies on the benchmark, one command each."""
