# Settings of the workflow (workflow/Snakefile); override any with --config KEY=VALUE.
exe: build/pipeline/fracture          # the fracture command, built by rule `build`
runs: runs/fig2                        # where the Fig. 2 runs go (one folder each)
realisations: 3                        # samples (mesh and placement seeds 1..N)
duration: 20.0                         # s of loading per curve (the paper's t / eta = 20)
