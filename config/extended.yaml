# Extended config: the thesis study plus the speed/accuracy, stability, lean,
# pulsatile and open-duct studies. Run with
#
#   snakemake --cores 2 --configfile config/extended.yaml
#
# (a --configfile replaces config/config.yaml, so the thesis study is repeated
# here). It is sized to finish in about 15 minutes on 2 cores with numba's loops
# cached (README, Cost; a machine's first run compiles them too). What was left out
# to fit (the finer resolutions that show convergence, the long runs and the
# costliest grids) is config/convergence.yaml, an overlay run on top of this one:
#
#   snakemake --cores 2 --configfile config/extended.yaml config/convergence.yaml
#
# Analysis pages: results/report/{tradeoff,extremes,lean,pulsatile,open}/analysis.html,
# summarised in the landing page's sections; the rules are
# workflow/rules/analysis.smk, the logic sph/study/.
#
# Each study says which page it feeds with `analysis:` (the names are free); the
# analysis page shows it, so its own study notebook is off (`study_notebook: false`;
# its tables are still results/<study>/tables/), except for the thesis study's.
#   tradeoff   the speed/accuracy page (Pareto front, orders, cost); several
#              tradeoff studies share the page, split by scene;
#   stability  one axis of the stability map: grid = kernel x that axis (and
#              optionally scene), everything else at the default (20 particles
#              across, shortest segment, steady state);
#   lean       the lean page: studies sweeping length_ratio (long against short
#              segment) and studies sweeping diameter (the thesis's fixed h
#              against h proportional to dx: lean_fixed_h beside thesis);
#   pulsatile  the Womersley page (results/report/pulsatile/analysis.html):
#              pulsatile cases (womersley given) of the channel and the pipe;
#   open       the open duct page (results/report/open/analysis.html): scenes
#              open_channel and open_pipe (Hagen-Poiseuille, development length
#              against Durst et al. 2005, health of the ends), with a periodic
#              reference case for the cost.
# Write floats with a dot (1.0e-3): YAML reads 1e-3 as text.
thesis_reference: config/thesis_reference.yaml

studies:
  thesis:
    description: "The thesis's Tables 5 and 6: two kernels x three resolutions x two diameters"
    analysis: lean
    grid:
      kernel: [gaussian, quadratic]
      particles: [900, 2500, 6400]
      diameter: [1.0e-3, 2.0e-3]
    fixed:
      t_end: 0.6
      output_interval: 0.01
      length_ratio: 3
    threads: 1
    compare_with_thesis: true
    case_notebooks: true

  tradeoff:
    description: "Speed against accuracy: five kernels x four resolutions, shortest segment, to steady state (nu t / D^2 = 0.5)"
    analysis: tradeoff
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      particles_across: [10, 20, 40, 80]
    fixed: &steady
      length_ratio: 0
      t_end: 0.5
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false

  tradeoff_pipe:
    description: "Speed against accuracy, 3D pipe: five kernels x 10/20 particles across, shortest segment, to steady state (nu t / R^2 = 2)"
    analysis: tradeoff
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      particles_across: [10, 20]
    fixed:
      scene: pipe
      length_ratio: 0
      t_end: 0.5
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false

  tradeoff_couette:
    description: "Speed against accuracy, start-up Couette flow: five kernels x 10/20/40 particles across, at nu t / D^2 = 0.1 (the start-up; at steady state the linear profile is exact for the wall model and the error sits at a ~0.01 % floor set by the rows sliding past each other)"
    analysis: tradeoff
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      particles_across: [10, 20, 40]
    fixed:
      scene: couette
      length_ratio: 0
      t_end: 0.1
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false

  # ---- stability map: one axis at a time around the default (20 across) ----
  extremes_dt:
    description: "Stability: time step factor (dt / the stable estimate)"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      dt_factor: [0.5, 1.0, 2.0, 4.0, 6.0, 8.0]
    fixed: &centre
      particles_across: 20
      length_ratio: 0
      t_end: 0.5
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
  extremes_h:
    description: "Stability: smoothing length / spacing"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      h_over_dx: [0.6, 0.8, 1.0, 1.5, 2.0, 2.5]
    fixed: *centre
    case_notebooks: false
    study_notebook: false
  extremes_c:
    description: "Stability: artificial sound speed c0 / v0"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      sound_speed_factor: [0.1, 1.0, 3.0, 10.0, 30.0]
    fixed: *centre
    case_notebooks: false
    study_notebook: false
  extremes_re:
    description: "Stability: Reynolds number v0 D / nu = 0.0125, 1, 12.5, 100 (v0 = Re nu / D)"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      v0: [1.25e-5, 1.0e-3, 1.25e-2, 0.1]
    fixed: *centre
    case_notebooks: false
    study_notebook: false
  extremes_coarse:
    description: "Stability: coarsest resolution, 5 particles across"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      particles_across: [5]
    fixed:
      length_ratio: 0
      t_end: 0.5
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
  extremes_fine:
    description: "Stability: finest resolution, 160 particles across; t_end 0.1 s (nu t / D^2 = 0.1, start-up, not steady) to bound the cost (~25x the steps of 20 across per unit time)"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      particles_across: [160]
    fixed:
      length_ratio: 0
      t_end: 0.1
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false
  extremes_layout:
    description: "Stability: initial layout (isotropic lattice or the thesis's random one)"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      layout: [lattice, random]
    fixed: *centre
    case_notebooks: false
    study_notebook: false
  extremes_jitter:
    description: "Stability: random displacement of the lattice, fraction of the spacing"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      jitter: [0.0, 0.05, 0.1, 0.2]
    fixed: *centre
    case_notebooks: false
    study_notebook: false
  extremes_re_random:
    description: "Stability: Reynolds number v0 D / nu = 1, 12.5, 100 from the random layout (relaxed before t = 0): the scheme's rules for disordered particles at every Reynolds number"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      v0: [1.0e-3, 1.25e-2, 0.1]
    fixed:
      <<: *centre
      layout: random
    case_notebooks: false
    study_notebook: false
  extremes_re_jitter:
    description: "Stability: Re 100 (v0 = 0.1) from a lattice jittered by 0.2 spacing"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      v0: [0.1]
    fixed:
      <<: *centre
      jitter: 0.2
    case_notebooks: false
    study_notebook: false
  extremes_shifting:
    description: "Stability: particle shifting (none / on / auto) on the random layout (relaxed before t = 0)"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      shifting: [none, "on", auto]
    fixed:
      <<: *centre
      layout: random
    case_notebooks: false
    study_notebook: false
  extremes_relaxation:
    description: "Stability: relaxation before t = 0 (none / auto) on the random layout"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      relaxation: [none, auto]
    fixed:
      <<: *centre
      layout: random
    case_notebooks: false
    study_notebook: false

  # ---- Taylor-Green vortex (L = 0.1 m, nu = 1e-6: Re = v0 L / nu) ----
  tradeoff_taylor_green:
    description: "Speed against accuracy: Taylor-Green vortex at Re 100 to t v0 / L = 2, defaults (continuity density, delta-SPH, shifting)"
    analysis: tradeoff
    grid:
      kernel: [quintic, wendland]
      particles_across: [16, 25, 50]
    fixed:
      scene: taylor_green
      diameter: 0.1
      v0: 1.0e-3
      t_end: 200.0
      output_interval: 20.0
    case_notebooks: false
    study_notebook: false
  tradeoff_taylor_green_re1000:
    description: "Taylor-Green vortex at Re 1000 to t v0 / L = 2"
    analysis: tradeoff
    grid:
      kernel: [quintic]
      particles_across: [25, 50]
    fixed:
      scene: taylor_green
      diameter: 0.1
      v0: 1.0e-2
      t_end: 20.0
      output_interval: 2.0
    case_notebooks: false
    study_notebook: false

  # ---- lean scenes ----
  lean_length:
    description: "Lean: the thesis's 3-diameter segment against the shortest periodic segment the support allows"
    analysis: lean
    grid:
      kernel: [gaussian, quintic, wendland]
      particles_across: [20, 40]
      length_ratio: [0, 3]
    fixed:
      t_end: 0.5
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false
  lean_fixed_h:
    description: "Lean: the thesis grid with the thesis's fixed smoothing length h = 1.73e-4 m (compare with study thesis, h proportional to the spacing); 900 particles here (2500: config/convergence.yaml); 6400 particles left out: the fixed h is 8 dx there (1800 neighbours, 24 wall layers), 336 s for one case on one core"
    analysis: lean
    grid:
      kernel: [gaussian, quadratic]
      particles: [900]
      diameter: [1.0e-3, 2.0e-3]
    fixed:
      smoothing_length: 1.73e-4
      t_end: 0.6
      output_interval: 0.01
      length_ratio: 3
    case_notebooks: false
    study_notebook: false

  # ---- pulsatile (Womersley) flow: alpha x resolution x kernel, channel and pipe ----
  # Pure oscillation F = F_v0 cos(omega t) from rest (pulse_mean 0: the flow reverses; a mean
  # flow would still be starting up after three periods at alpha >= 10 and dominate the error).
  # D = 1 mm, nu = 1e-6: the period is 1.571 s / alpha^2. One study per run length.
  pulsatile_a1:
    description: "Pulsatile flow, alpha = 1 (period 1.571 s): channel and pipe at 10 across, two kernels, 1.27 periods from rest (the transient is gone after 0.2 periods)"
    analysis: pulsatile
    grid:
      scene: [poiseuille, pipe]
      kernel: [quintic, wendland]
    fixed:
      particles_across: 10
      womersley: 1.0
      pulse_mean: 0.0
      length_ratio: 0
      t_end: 2.0
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
  pulsatile_channel_a4:
    description: "Pulsatile channel flow, alpha = 4 (period 0.098 s): two kernels x 20/40 across, 3.05 periods from rest"
    analysis: pulsatile
    grid:
      kernel: [quintic, wendland]
      particles_across: [20, 40]
    fixed: &pulse4
      scene: poiseuille
      womersley: 4.0
      pulse_mean: 0.0
      length_ratio: 0
      t_end: 0.3
      output_interval: 0.005
    case_notebooks: false
    study_notebook: false
  pulsatile_pipe_a4:
    description: "Womersley pipe flow, alpha = 4 (period 0.098 s): two kernels x 10/20 across, 3.05 periods from rest"
    analysis: pulsatile
    grid:
      kernel: [quintic, wendland]
      particles_across: [10, 20]
    fixed:
      <<: *pulse4
      scene: pipe
    case_notebooks: false
    study_notebook: false
  pulsatile_channel_a10_20:
    description: "Pulsatile channel flow, alpha = 10 and 20 (periods 15.7 and 3.9 ms): two kernels x 20/40 across, 0.04 s from rest (2.5 and 10.2 periods)"
    analysis: pulsatile
    grid:
      womersley: [10.0, 20.0]
      kernel: [quintic, wendland]
      particles_across: [20, 40]
    fixed: &pulse10
      scene: poiseuille
      pulse_mean: 0.0
      length_ratio: 0
      t_end: 0.04
      output_interval: 0.0005
    case_notebooks: false
    study_notebook: false
  pulsatile_pipe_a10_20:
    description: "Womersley pipe flow, alpha = 10 and 20 (periods 15.7 and 3.9 ms): two kernels at 10 across (20 across: config/convergence.yaml), 0.04 s from rest (2.5 and 10.2 periods)"
    analysis: pulsatile
    grid:
      womersley: [10.0, 20.0]
      kernel: [quintic, wendland]
      particles_across: [10]
    fixed:
      <<: *pulse10
      scene: pipe
    case_notebooks: false
    study_notebook: false

  # ---- the open duct: inlet and outlet (scenes open_channel, open_pipe) ----
  # D = 1 mm, nu = 1e-6; Re = U D / nu with U the mean speed (channel v0 = 1.5 U, pipe 2 U).
  # Hagen-Poiseuille: pressure-driven at Re 1 and 0.5 (channel) and 1 and 0.5 (pipe), from rest
  # to nu t / D^2 = 1 (channel) and 0.3 (pipe: its slowest mode decays 2.3x faster).
  open_hagen_poiseuille:
    description: "Open channel, pressure-driven: two pressure drops at 10 across (20 across: config/convergence.yaml), 5 D long, from rest to nu t / D^2 = 1"
    analysis: open
    grid:
      v0: [7.5e-4, 1.5e-3]
      particles_across: [10]
    fixed: &open
      scene: open_channel
      inlet: pressure
      length_ratio: 5.0
      t_end: 1.0
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
  open_pipe_hagen_poiseuille:
    description: "Open pipe (3D), pressure-driven: two pressure drops at 8 across, 3 D long, to nu t / D^2 = 0.3"
    analysis: open
    grid:
      v0: [1.0e-3, 2.0e-3]
    fixed:
      scene: open_pipe
      inlet: pressure
      particles_across: 8
      length_ratio: 3.0
      t_end: 0.3
      output_interval: 0.02
    case_notebooks: false
    study_notebook: false
  # Development from a plug inflow: the domain about twice Durst's L_e plus 2 D, three
  # flow-through times; the case pages show the developing profile. 100 outputs: the
  # development length is read on the mean line of the last quarter of them (25 samples;
  # one sample's 99 % point scatters by +-8 % at Re 100, 20 across).
  open_entrance_re10:
    description: "Open channel, plug inflow at Re 10: 10 across (20 across: config/convergence.yaml), 4 D long, 3 flow-through times"
    analysis: open
    grid:
      particles_across: [10]
    fixed:
      scene: open_channel
      inlet: plug
      v0: 0.015
      length_ratio: 4.0
      t_end: 1.2
      output_interval: 0.012
    case_notebooks: true
    study_notebook: false
  open_entrance_re50:
    description: "Open channel, plug inflow at Re 50: 10 across (20 across: config/convergence.yaml), 6 D long, 3.3 flow-through times"
    analysis: open
    grid:
      particles_across: [10]
    fixed:
      scene: open_channel
      inlet: plug
      v0: 0.075
      length_ratio: 6.0
      t_end: 0.4
      output_interval: 0.004
    case_notebooks: false
    study_notebook: false
  open_entrance_re100:
    description: "Open channel, plug inflow at Re 100: 10 across (20 across: config/convergence.yaml), 10 D long, 3 flow-through times"
    analysis: open
    grid:
      particles_across: [10]
    fixed:
      scene: open_channel
      inlet: plug
      v0: 0.15
      length_ratio: 10.0
      t_end: 0.3
      output_interval: 0.003
    case_notebooks: false
    study_notebook: false
  open_periodic_reference:
    description: "The periodic channel at the open channel's resolution, length and Re 1 (the cost reference)"
    analysis: open
    grid:
      particles_across: [20]
    fixed:
      scene: poiseuille
      v0: 1.5e-3
      length_ratio: 5.0
      t_end: 1.0
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
