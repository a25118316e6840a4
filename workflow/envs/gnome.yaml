# The software of every rule, for `snakemake --sw-deployment-method conda`:
# the packages pyproject.toml declares, and the gnome library of this checkout
# (the path is relative to this file).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python >=3.11
  - numpy >=1.26,<3
  - scipy >=1.11,<2
  - pandas >=2.1,<4
  - matplotlib-base >=3.8,<4
  - ezc3d >=1.5,<2
  - pyyaml >=6,<7
  - snakemake-minimal >=9,<10
  - pillow >=10,<14
  - nbformat >=5.10,<6
  - nbconvert-core >=7.16,<8
  - nbclient >=0.10,<1
  - ipykernel >=6.29,<8
  - jupyter_core >=5.7,<6
  - jinja2 >=3.1,<4
  - pip
  - pip:
      - -e ../..
