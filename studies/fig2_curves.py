"""The curves of Fig. 2 (b), (c), (d) of the oedometric test: one definition for the workflow
(workflow/Snakefile, which runs them) and for the chart (studies/fig2_chart.py, which draws them).

A run is named by what it changes in pipeline/scenes/oedometer.toml; a curve of a panel is one
run. Panel (b)'s 2300 kPa/s curve and panel (c)'s r = 0.25 curve are the same run.
Panel (d) gives the fracture strength sigma_f = 5.5 MPa: sigma0 = r sigma_f is set for each r.
Hold stresses are ours (the paper gives none): 400 kPa for (b) and (c) (docs/oedometer.md, "Hold
stress"), scaled with the fracture strength for (d): 0.4 MPa x 5.5 / 3.6 = 0.61 MPa keeps
hold / sigma_f at panel (c)'s r = 0.25 value.
"""

# run name -> --set overrides (SI units: Pa, Pa/s, 1)
RUNS = {
    "fast_r025": ["material.sigma0=0.9e6", "material.r=0.25", "loading.stress_rate=2.3e6"],
    "slow_r025": ["material.sigma0=0.9e6", "material.r=0.25", "loading.stress_rate=2.3e5"],
    "fast_r050": ["material.sigma0=0.9e6", "material.r=0.5", "loading.stress_rate=2.3e6"],
    "strong_r017": [f"material.sigma0={0.17 * 5.5e6!r}", "material.r=0.17",
                    "loading.stress_rate=1.8e5", "loading.hold_stress=6.1e5"],
    "strong_r050": [f"material.sigma0={0.5 * 5.5e6!r}", "material.r=0.5",
                    "loading.stress_rate=1.8e5", "loading.hold_stress=6.1e5"],
}

# panel -> [(label, run name)]; the x axis is t / t_F for (b), t / eta for (c) and (d)
PANELS = {
    "b": [("2300 kPa/s", "fast_r025"), ("230 kPa/s", "slow_r025")],
    "c": [("r = 0.25", "fast_r025"), ("r = 0.5", "fast_r050")],
    "d": [("r = 0.17", "strong_r017"), ("r = 0.5", "strong_r050")],
}

# Every run: no pictures, VTK frames only at the first and last step (the workflow wants
# curves), and the overlaps projected after each step: the velocity law alone keeps the overlaps
# of a collapse to the run's end (in 16 of 17 members of Fig. 2 made without it, beyond the
# bound at most series rows), while with the projection the paper sample's series rows are
# overlap-free and its physics the same by ensemble (docs/ensembles.md, "How long overlaps
# stay"). The realisation's seeds are added per run.
COMMON = ["output.pictures=false", "output.frame_interval=0", "experimental.overlap_projection=1.0"]


def realisation_overrides(k):
    """Realisation k (1, 2, ...): its own Poisson-disk seeds and grain placement."""
    return [f"grains.mesh_seed={k}", f"box.placement_seed={k}"]
