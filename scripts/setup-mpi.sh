#!/usr/bin/env bash
# What the trainer's `mpi` feature needs (Debian/Ubuntu): OpenMPI (openmpi-bin: mpirun;
# libopenmpi-dev: the library and mpicc, which rsmpi's build probes) and libclang-dev (rsmpi
# generates its MPI bindings with bindgen). No-op when everything is installed; without
# root or apt-get it prints what to install. MPICH, or a cluster's own MPI with its mpicc on
# the PATH, works as well: rsmpi builds against whichever mpicc it finds.
#   scripts/setup-mpi.sh [--check]
# Then: cargo build --release -p trainer --features mpi
#       mpirun -n 2 target/release/trainer data/runs/walk.toml   (docs/USAGE.md, "Training on a cluster")
set -euo pipefail
# With recommendations: openmpi-bin's include ssh (mpirun's launcher for other machines).
. "$(dirname "${BASH_SOURCE[0]}")/apt-ensure.sh"
apt_ensure setup-mpi "install an MPI library with its mpicc and libclang yourself" "$@" -- \
  openmpi-bin libopenmpi-dev libclang-dev
