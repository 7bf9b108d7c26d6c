# Pipeline config. Checked against workflow/schemas/config.schema.yaml and,
# case by case, by sph.params.validate before any job runs.
#
# studies: name -> {grid: {param: [values...]}, fixed: {param: value}, options}
#   Every combination of the grid lists is one case (one simulation job);
#   parameter names are those `python -m sph params` prints.
#   Write floats with a dot (1.0e-3): YAML reads 1e-3 as text.
thesis_reference: config/thesis_reference.yaml

studies:
  thesis:
    description: "The thesis's Tables 5 and 6: two kernels x three resolutions x two diameters"
    grid:
      kernel: [gaussian, quadratic]
      particles: [900, 2500, 6400]
      diameter: [1.0e-3, 2.0e-3]
    fixed:
      t_end: 0.6
      output_interval: 0.01
      length_ratio: 3
    threads: 1               # threads per simulation job
    compare_with_thesis: true
    case_notebooks: true
    study_notebook: true
