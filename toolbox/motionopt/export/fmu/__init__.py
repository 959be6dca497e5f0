"""Trajectory-source FMUs (FMI 2.0 / 3.0 Co-Simulation): `description` generates every per-FMU
file from one signal description, `table` is the embedded table format, `build` compiles and zips."""
