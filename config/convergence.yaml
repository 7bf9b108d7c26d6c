# Convergence overlay: what config/extended.yaml leaves out to finish in about 15
# minutes on 2 cores. Run it on top of the extended config (the files merge, this
# one last: a study named in both takes this file's values, lists replaced whole):
#
#   snakemake --cores 2 --configfile config/extended.yaml config/convergence.yaml
#
# Only the added cases run; the extended ones are reused (their jobs took about 1150 s
# summed, about 10 minutes on 2 cores, in the last full runs, and the open pipe at Re 50
# about 9 min more on one core): the open channel's Hagen-Poiseuille flow and development
# at 20 across (Re 10, 50, 100: the convergence of the development length), the Womersley
# pipe at alpha 10 and 20 at 20 across, the open pipe's development at Re 10 (8 and 12
# across) and 50 (3D) and its Hagen-Poiseuille flow at 20 across (5 D: 285 s and 423 s
# on one core),
# 10 flow-through times of both inlets (the ends' long-run health), the planar channel
# against the round pipe (the thesis's grid at 17 and 29 particles across), the
# thesis's fixed h at 2500 particles and the stability of the periodic pipe at Re 100 per
# kernel (its lattice; about 1200 s summed on one core: it would take the extended run
# past 15 minutes).
studies:
  extremes_pipe_re100:
    description: "Stability: the periodic 3D pipe at Re 100 (v0 = 0.1), 10 across, shortest segment, to t = 0.8 s: do its sliding rows keep their lattice? (the pairing instability: README, 'Where the lattice gives way')"
    analysis: stability
    grid:
      kernel: [gaussian, quadratic, cubic, quintic, wendland]
      v0: [0.1]
    fixed:
      scene: pipe
      particles_across: 10
      length_ratio: 0
      t_end: 0.8  # every clump of the measured kernels forms by 0.75 s
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false
  open_hagen_poiseuille:
    description: "Open channel, pressure-driven: two pressure drops x 10/20 across, 5 D long, from rest to nu t / D^2 = 1"
    grid:
      particles_across: [10, 20]
  pulsatile_pipe_a10_20:
    description: "Womersley pipe flow, alpha = 10 and 20 (periods 15.7 and 3.9 ms): two kernels x 10/20 across, 0.04 s from rest (2.5 and 10.2 periods)"
    grid:
      particles_across: [10, 20]
  open_entrance_re10:
    description: "Open channel, plug inflow at Re 10: 10/20 across, 4 D long, 3 flow-through times"
    grid:
      particles_across: [10, 20]
  open_entrance_re50:
    description: "Open channel, plug inflow at Re 50: 10/20 across, 6 D long, 3.3 flow-through times"
    grid:
      particles_across: [10, 20]
  open_entrance_re100:
    description: "Open channel, plug inflow at Re 100: 10/20 across, 10 D long, 3 flow-through times"
    grid:
      particles_across: [10, 20]
  lean_fixed_h:
    description: "Lean: the thesis grid with the thesis's fixed smoothing length h = 1.73e-4 m (compare with study thesis, h proportional to the spacing); 6400 particles left out: the fixed h is 8 dx there (1800 neighbours, 24 wall layers), 336 s for one case on one core"
    grid:
      particles: [900, 2500]
  open_pipe_entrance_re10:
    description: "Open pipe (3D), plug inflow at Re 10: 8/12 across, 3 D long, 3.3 flow-through times (12 across: about 13 min on one core)"
    analysis: open
    grid:
      particles_across: [8, 12]
    fixed:
      scene: open_pipe
      inlet: plug
      v0: 0.02
      length_ratio: 3.0
      t_end: 1.0
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false
  open_pipe_hagen_poiseuille_20:
    description: "Open pipe (3D), pressure-driven: two pressure drops at 20 across, 5 D long, to nu t / D^2 = 0.3 (about 5 and 7 min on one core)"
    analysis: open
    grid:
      v0: [1.0e-3, 2.0e-3]
    fixed:
      scene: open_pipe
      inlet: pressure
      particles_across: 20
      length_ratio: 5.0
      t_end: 0.3
      output_interval: 0.02
    case_notebooks: false
    study_notebook: false
  open_pipe_entrance_re50:
    description: "Open pipe (3D), plug inflow at Re 50: 8 across, 6 D long (Durst's L_e about 3 D plus the developed window), 3 flow-through times; about 9 min on one core"
    analysis: open
    grid:
      particles_across: [8]
    fixed:
      scene: open_pipe
      inlet: plug
      v0: 0.1
      length_ratio: 6.0
      t_end: 0.36
      output_interval: 0.0036
    case_notebooks: false
    study_notebook: false
  # Long-run health: 10 flow-through times (L / U) of each kind of inlet, 10 across.
  open_health_pressure:
    description: "Open channel, pressure-driven at Re 1, 10 across, 5 D long: 10 flow-through times (50 s)"
    analysis: open
    grid:
      particles_across: [10]
    fixed:
      scene: open_channel
      inlet: pressure
      v0: 1.5e-3
      length_ratio: 5.0
      t_end: 50.0
      output_interval: 0.5
    case_notebooks: false
    study_notebook: false
  open_health_plug:
    description: "Open channel, plug inflow at Re 10, 10 across, 4 D long: 10 flow-through times (4 s)"
    analysis: open
    grid:
      particles_across: [10]
    fixed:
      scene: open_channel
      inlet: plug
      v0: 0.015
      length_ratio: 4.0
      t_end: 4.0
      output_interval: 0.05
    case_notebooks: false
    study_notebook: false

  # ---- planar channel against round pipe (the thesis's model against the real pipe) ----
  channel_pipe:
    description: "The thesis's grid (kernel x resolution x diameter) on the planar channel and the 3D pipe, matched by particles across (17 and 29: the thesis's 900 and 2500 over 3 diameters), driven by the thesis's body force and by the same centre-line velocity"
    analysis: scenes
    grid:
      scene: [poiseuille, pipe]
      forcing: [thesis, v0]
      kernel: [gaussian, quadratic]
      particles_across: [17, 29]
      diameter: [1.0e-3, 2.0e-3]
    fixed:
      length_ratio: 0
      t_end: 0.6
      output_interval: 0.01
    case_notebooks: false
    study_notebook: false

