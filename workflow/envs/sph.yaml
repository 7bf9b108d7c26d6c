# Software of every job (for `snakemake --use-conda`; without it the jobs use
# the environment Snakemake runs in, e.g. the project's .venv).  The sph
# package itself is not installed here: the job scripts import the one the
# workflow runs with, or else the one of this repository (sys.path / PYTHONPATH).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - numpy >=1.26,<3
  - scipy >=1.11,<2
  - numba >=0.60,<1
  - xarray >=2024.1
  - netcdf4 >=1.6,<2
  - pyyaml >=6,<7
  - matplotlib-base >=3.8,<4
  - pandas
  - papermill >=2.5,<3
  - nbconvert >=7,<8
  - ipykernel >=6,<8
