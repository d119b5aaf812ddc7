// Grain outlines to glued-particle assemblies (docs/model.md §4).
//
// Method: Poisson-disk seeds inside the outline at a minimum spacing s = spacing_factor * L
// (L the target particle size); their Delaunay triangulation (CGAL) gives each seed's
// neighbours; each particle is the seed's Voronoi cell clipped to the outline, so the
// particles tile the grain exactly; each interface is a shared cell edge. The spacing rule,
// the convexity restriction and the alternatives set aside are in docs/mesher.md.
//
// Only convex outlines are meshed. In a non-convex outline a Voronoi cell clipped to the
// outline can be non-convex or even split in pieces across a notch; rather than return such
// cells (or split them silently) the mesher refuses the outline with MesherError naming the
// reflex corner.
//
// This header trades plain project types only; CGAL stays in mesher/src.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fracture/mesher/geometry.hpp"
#include "fracture/mesher/outline.hpp"

namespace fracture::mesher {

/// s / L, seed spacing over particle size. Bridson sampling at spacing s leaves 0.6158 / s^2
/// seeds per unit area in the bulk (measured, docs/mesher.md), so a mean cell area of
/// pi L^2 / 4 needs s = sqrt(0.6158 pi / 4) L = 0.6954 L.
inline constexpr double spacing_factor = 0.6954;

/// Seeds keep this fraction of s away from the outline. Without a margin seeds crowd the
/// boundary (30% more particles than the area rule at L = D/3); with s/4 the count follows
/// area / (pi L^2 / 4) within 1-2% from L = D/50 to L = D/3 (docs/mesher.md).
inline constexpr double boundary_margin_factor = 0.25;

struct MeshOptions {
  double particle_size = 0.0055; ///< L, metres: diameter of the disk of the mean cell area
  double thickness = 1.0;        ///< out-of-plane thickness e, metres (interface area = l e)
  std::int64_t max_particles = 2'000'000; ///< refuse when the estimated count exceeds this
  /// Shared edges shorter than this fraction of L are not interfaces (the two cells touch at
  /// a near-point, typically four nearly cocircular seeds). Their length is reported.
  double min_interface_fraction = 1e-6;
};

/// A rigid particle: a convex, counter-clockwise polygon.
struct Particle {
  std::vector<Point> polygon;      ///< vertices, metres, counter-clockwise, convex
  std::vector<int> edge_neighbour; ///< across edge k (polygon[k] -> polygon[k+1]): the particle
                                   ///< index there, or -1 on the outline
  Point seed;                      ///< the Poisson-disk seed the cell belongs to, metres
  double area = 0.0;               ///< m^2 (mass = density * area * thickness)
  Point centroid;                  ///< metres
  double inertia_per_mass = 0.0;   ///< polar moment about the centroid per unit mass, m^2
  int grain = 0;                   ///< index of the grain (outline) it tiles
};

/// A glued interface: the edge shared by particles a < b of the same grain.
struct Interface {
  int a = 0, b = 0;    ///< particle indices, a < b
  Point midpoint;      ///< centre of the shared edge, metres (the force acts here)
  Point normal;        ///< unit normal from a to b
  Point start, end;    ///< edge end points, metres, in particle a's counter-clockwise order
  double length = 0.0; ///< metres
  double area = 0.0;   ///< length * thickness, m^2
};

struct GrainInfo {
  Outline outline;
  double outline_area = 0.0; ///< m^2
  int first_particle = 0;    ///< particles [first_particle, first_particle + particles)
  int particles = 0;
  int first_interface = 0; ///< interfaces [first_interface, first_interface + interfaces)
  int interfaces = 0;
  std::uint64_t seed = 0;         ///< seed of this grain's sampling
  int short_edges_dropped = 0;    ///< shared edges below min_interface_fraction * L
  double short_edge_length = 0.0; ///< their total length, metres
};

/// One or several meshed grains. Interfaces join particles of the same grain only: grains
/// touch but are not glued to each other (docs/model.md §4).
struct Assembly {
  std::vector<Particle> particles;
  std::vector<Interface> interfaces;
  std::vector<GrainInfo> grains;
  double particle_size = 0.0; ///< L, metres
  double spacing = 0.0;       ///< seed spacing s, metres
  double thickness = 1.0;     ///< metres
};

/// Seed spacing for particle size L, metres.
double seed_spacing(double particle_size);

/// Expected particle count for an area (m^2) and particle size L: area / (pi L^2 / 4).
double estimated_particle_count(double area, double particle_size);

/// Meshes one outline as grain `grain` with seed `seed`. Throws MesherError for a non-convex
/// outline, a bad particle size, or an estimated count above options.max_particles.
Assembly mesh_grain(const Outline& outline, const MeshOptions& options, std::uint64_t seed,
                    int grain = 0);

/// Meshes every outline; grain k uses derive_seed(seed, k). Checks the estimated total count
/// before meshing anything.
Assembly mesh_assembly(const std::vector<Outline>& outlines, const MeshOptions& options,
                       std::uint64_t seed);

} // namespace fracture::mesher
