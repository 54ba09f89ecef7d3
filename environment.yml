# Conda users: `conda env create -f environment.yml && conda activate pdr`.
# The Python packages come from requirements.lock, the same exact versions `make` installs.
name: pdr
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements.lock
      - -e .
