# benchmarks are added by later issues
