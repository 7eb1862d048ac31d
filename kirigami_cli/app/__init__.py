"""Use cases the CLI calls: design a target into files, predict a sheet."""
