# Published results of the 2018 thesis (start-up Poiseuille flow, 2D SPH),
# Tables 5 and 6 ("Error relativo"), transcribed from
# shared/thesis/000_fbc1ef2a19ba8cd3.txt (around line 1248).
# Values are percent in the thesis's metric (our `error_thesis`: mean over
# profile bins of |u_bin - u_exact| / |u_exact|); "Diverge" = the run blew up.
# The neighbour counts are the thesis's "partículas vecinas" per row.
source: "2018 thesis, Chapter 3, Tables 5 and 6"
metric: error_thesis
unit: percent
fixed:            # the thesis's set-up common to every cell
  t_end: 0.6
  length_ratio: 3
kernels: [gaussian, quadratic]
tables:
  - table: 5
    diameter: 2.0e-3
    rows:
      - {particles: 900,  neighbours: 5,  gaussian: 6.57,    quadratic: 5.54}
      - {particles: 2500, neighbours: 10, gaussian: 4.28,    quadratic: 4.51}
      - {particles: 6400, neighbours: 30, gaussian: Diverge, quadratic: 3.86}
  - table: 6
    diameter: 1.0e-3
    rows:
      - {particles: 900,  neighbours: 19,  gaussian: 11.9,    quadratic: 10.0}
      - {particles: 2500, neighbours: 47,  gaussian: 14.26,   quadratic: 6.07}
      - {particles: 6400, neighbours: 100, gaussian: Diverge, quadratic: 5.95}
