"""Outside SubmarinePlant.fmu: how it is built (fmu_spec) and tools that run it (manoeuvre)."""
