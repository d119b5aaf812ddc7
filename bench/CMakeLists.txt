# benchmarks: one program per module; run from bench/README.md, never in ctest
