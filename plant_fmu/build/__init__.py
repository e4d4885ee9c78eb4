"""Outside SubmarinePlant.fmu (the word every package uses for it: build/): how it is built (fmu_spec,
native_plant, native_fmu) and a command that runs it alone (manoeuvre)."""
