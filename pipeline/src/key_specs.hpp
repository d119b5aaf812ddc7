// The entries of the key tables (key_table.hpp) that more than one scene kind reads: one entry
// per quantity, so that every kind that has it reads it under one name, with one unit, default
// and range (key_specs_shared.cpp). The kinds' own entries and the tables themselves are in
// key_specs_kinds.cpp. Internal to pipeline/src.
#pragma once

#include "key_table.hpp"

namespace fracture::pipeline::detail::keys {

// The interface law (read_material).
extern const KeySpec material_r, material_sigma0, material_sigma_f, material_m, material_eta,
    material_mu;
// Rigid bodies and their contacts (read_bodies).
extern const KeySpec material_thickness, material_density, contact_friction;
// Time stepping (read_time_stepping).
extern const KeySpec solver_dt, solver_theta, solver_gravity;
// NLGS (read_nlgs).
extern const KeySpec solver_max_iterations, solver_tolerance, solver_check_every,
    solver_skip_open_rows, nlgs_norm, nlgs_order, nlgs_threads, nlgs_shuffle_seed, nlgs_relaxation,
    nlgs_acceleration;
// Solver method and policies (read_solver_method, read_solver_policies, read_compliance).
extern const KeySpec solver_method, solver_damage_update, solver_hinges, solver_force_threads,
    solver_contact_solver, solver_compliance, fracture_policy, crack_forces, gap_closure,
    redetections, newton_tolerance, newton_impulse_growth_limit, newton_selection_slack,
    newton_diverge_iterations, newton_max_iterations, newton_stall_iterations,
    newton_selection_threshold_factor, newton_backoff_steps;
// Grains (read_grain_source), shared by grain_crush and oedometer.
extern const KeySpec grains_files, grains_glob, grains_generate, grains_count, grains_extend,
    grains_diameter_min, grains_diameter_max, grains_vertices_min, grains_vertices_max,
    grains_area_min, grains_area_max, grains_concavity, grains_seed, grains_particle_size,
    grains_mesh_seed;
// Ramp-and-hold platen loading (read_ramp_hold) and the platen's gap.
extern const KeySpec loading_stress_rate, loading_hold_stress, loading_duration, platen_gap;
// Outputs (read_interval, read_frame_output) and contact-problem exports.
extern const KeySpec output_interval, output_frame_interval, output_pictures,
    output_contact_problems_every, output_contact_problems_max, output_overlap_events;

} // namespace fracture::pipeline::detail::keys
