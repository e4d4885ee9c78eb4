"""Outside Controller8080.fmu: how it is built (fmu_spec; the assembler and the ROM build follow)."""
