"""Studies: scenarios, the generic scenario for any leg, outputs, figures, reports, benchmarks."""
