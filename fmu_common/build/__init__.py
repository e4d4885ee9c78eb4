"""Outside every FMU: building an FMU with pythonfmu and patching its model description."""
