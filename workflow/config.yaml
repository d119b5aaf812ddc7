# Settings of the workflow (workflow/Snakefile); override any with --config KEY=VALUE.
exe: build/pipeline/fracture          # the fracture command, built by rule `build`
runs: runs/fig2                        # where the Fig. 2 runs go (one folder each)
realisations: 8                        # samples per Fig. 2 curve and hold stress (seeds 1..N)
fig2_name: fig2                        # the Fig. 2 ensembles: <ensemble_runs>/<fig2_name>/<run>
duration: 20.0                         # s of loading per curve (the paper's t / eta = 20)
# Ensembles (`fracture ensemble`, one member per job: rule ensemble_member, target
# ensemble_<name>); each is scene, realisations, vary (sample | perturbation), first_seed, sets.
ensemble_runs: runs/ensembles          # where the ensembles go (one folder each)
kept_ensembles: [fig2, hold]           # their completed members kept in results/ensembles (docs/workflow.md)
ensembles:
  smoke:                               # CI: four members of the small scene for 0.05 s
    scene: pipeline/scenes/oedometer_small.toml
    realisations: 4
    vary: sample
    first_seed: 1
    sets: ["loading.duration=0.05", "output.pictures=false", "output.frame_interval=0"]
