#include "fracture/output/fclib_file.hpp"

// fclib.h declares C functions without extern "C" guards.
extern "C" {
#include <fclib.h>
}
#include <hdf5.h>

#include <memory>
#include <stdexcept>

#include "fracture/output/atomic_file.hpp"

namespace fracture::output {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error("FCLib file " + path.string() + ": " + what);
}

void check_rows(const FclibRows& r, int contacts, const std::filesystem::path& path) {
  const std::size_t n = r.rows(), nb = r.bodies();
  if (r.body_b.size() != n || r.kind.size() != n) fail(path, "/fracture_rows: ragged row fields");
  for (std::size_t f = 0; f < r.row.size(); ++f) {
    if (r.row[f].size() != n) {
      fail(path, std::string("/fracture_rows/") + kFclibRowFields[f] + " has " +
                     std::to_string(r.row[f].size()) + " entries, expected " + std::to_string(n));
    }
  }
  for (std::size_t f = 0; f < r.body.size(); ++f) {
    if (r.body[f].size() != nb) {
      fail(path, std::string("/fracture_rows/") + kFclibBodyFields[f] + " has " +
                     std::to_string(r.body[f].size()) + " entries, expected " + std::to_string(nb));
    }
  }
  std::size_t contact_rows = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (r.body_a[k] < 0 || r.body_b[k] < 0 || static_cast<std::size_t>(r.body_a[k]) >= nb ||
        static_cast<std::size_t>(r.body_b[k]) >= nb) {
      fail(path, "/fracture_rows: row " + std::to_string(k) + " names a body outside [0, " +
                     std::to_string(nb) + ")");
    }
    if (r.kind[k] != 0 && r.kind[k] != 1) {
      fail(path, "/fracture_rows: row " + std::to_string(k) + " has kind " +
                     std::to_string(r.kind[k]) + " (0 contact, 1 interface)");
    }
    contact_rows += r.kind[k] == 0 ? 1 : 0;
  }
  if (contact_rows != static_cast<std::size_t>(contacts)) {
    fail(path, "/fracture_rows has " + std::to_string(contact_rows) +
                   " contact rows, /fclib_local " + std::to_string(contacts) + " contacts");
  }
}

// Closes an HDF5 handle on scope exit.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

template <class T>
void write_dataset(hid_t group, const char* name, const std::vector<T>& values, hid_t type,
                   const std::filesystem::path& path) {
  const hsize_t dims[1] = {values.size()};
  const Handle space{H5Screate_simple(1, dims, nullptr), H5Sclose};
  const Handle set{H5Dcreate2(group, name, type, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose};
  if (space.id < 0 || set.id < 0) fail(path, std::string("creating /fracture_rows/") + name);
  if (!values.empty() && H5Dwrite(set.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    fail(path, std::string("writing /fracture_rows/") + name);
}

template <class T>
std::vector<T> read_dataset(hid_t group, const char* name, hid_t type,
                            const std::filesystem::path& path) {
  if (H5Lexists(group, name, H5P_DEFAULT) <= 0)
    fail(path, std::string("no /fracture_rows/") + name);
  const Handle set{H5Dopen2(group, name, H5P_DEFAULT), H5Dclose};
  const Handle space{set.id >= 0 ? H5Dget_space(set.id) : -1, H5Sclose};
  if (set.id < 0 || space.id < 0 || H5Sget_simple_extent_ndims(space.id) != 1)
    fail(path, std::string("/fracture_rows/") + name + " is not a 1D dataset");
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  if (n < 0) fail(path, std::string("/fracture_rows/") + name + " is unreadable");
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(set.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(path, std::string("reading /fracture_rows/") + name);
  return out;
}

void write_rows(const std::filesystem::path& file, const FclibRows& r,
                const std::filesystem::path& path) {
  const Handle f{H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
  if (f.id < 0) fail(path, "reopening to write /fracture_rows");
  const Handle g{H5Gcreate2(f.id, "/fracture_rows", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Gclose};
  if (g.id < 0) fail(path, "creating /fracture_rows");
  write_dataset(g.id, "body_a", r.body_a, H5T_NATIVE_INT64, path);
  write_dataset(g.id, "body_b", r.body_b, H5T_NATIVE_INT64, path);
  write_dataset(g.id, "kind", r.kind, H5T_NATIVE_INT64, path);
  for (std::size_t k = 0; k < r.row.size(); ++k)
    write_dataset(g.id, kFclibRowFields[k], r.row[k], H5T_NATIVE_DOUBLE, path);
  for (std::size_t k = 0; k < r.body.size(); ++k)
    write_dataset(g.id, kFclibBodyFields[k], r.body[k], H5T_NATIVE_DOUBLE, path);
}

FclibRows read_rows(const std::filesystem::path& path) {
  const Handle f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  const Handle g{f.id >= 0 ? H5Gopen2(f.id, "/fracture_rows", H5P_DEFAULT) : -1, H5Gclose};
  if (g.id < 0) fail(path, "cannot open /fracture_rows");
  FclibRows r;
  r.body_a = read_dataset<std::int64_t>(g.id, "body_a", H5T_NATIVE_INT64, path);
  r.body_b = read_dataset<std::int64_t>(g.id, "body_b", H5T_NATIVE_INT64, path);
  r.kind = read_dataset<std::int64_t>(g.id, "kind", H5T_NATIVE_INT64, path);
  for (std::size_t k = 0; k < r.row.size(); ++k)
    r.row[k] = read_dataset<double>(g.id, kFclibRowFields[k], H5T_NATIVE_DOUBLE, path);
  for (std::size_t k = 0; k < r.body.size(); ++k)
    r.body[k] = read_dataset<double>(g.id, kFclibBodyFields[k], H5T_NATIVE_DOUBLE, path);
  return r;
}

void check(const FclibLocal& p, const std::filesystem::path& path) {
  const auto m = static_cast<std::size_t>(2 * p.contacts);
  if (p.contacts < 0 || p.column_start.size() != m + 1 || p.q.size() != m ||
      p.mu.size() != static_cast<std::size_t>(p.contacts) || p.row_index.size() != p.value.size() ||
      static_cast<std::size_t>(p.column_start.back()) != p.value.size()) {
    fail(path, "inconsistent problem sizes (" + std::to_string(p.contacts) + " contacts)");
  }
  if ((!p.guess_r.empty() && p.guess_r.size() != m) ||
      (!p.solution_r.empty() && (p.solution_r.size() != m || p.solution_u.size() != m))) {
    fail(path, "guess or solution of the wrong size");
  }
  if (p.rows) check_rows(*p.rows, p.contacts, path);
}

// FCLib takes non-const pointers; it only reads through them when writing.
template <class T> T* data(const std::vector<T>& v) {
  return const_cast<T*>(v.data());
}
char* text(const std::string& s) {
  return const_cast<char*>(s.c_str());
}

// Which top-level groups an HDF5 file has. FCLib's readers end the process (exit) when a group
// they look for is missing or the file is not HDF5, so every read is guarded by this first.
struct Groups {
  bool hdf5 = false, local = false, solution = false, guesses = false, rows = false;
};

Groups groups_of(const std::filesystem::path& path) {
  Groups g;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // errors are reported by return values here
  if (H5Fis_hdf5(path.c_str()) <= 0) return g;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return g;
  g.hdf5 = true;
  g.local = H5Lexists(file, "/fclib_local", H5P_DEFAULT) > 0 &&
            H5Lexists(file, "/fclib_local/W", H5P_DEFAULT) > 0 &&
            H5Lexists(file, "/fclib_local/vectors", H5P_DEFAULT) > 0;
  g.solution = H5Lexists(file, "/solution", H5P_DEFAULT) > 0;
  g.guesses = H5Lexists(file, "/guesses", H5P_DEFAULT) > 0;
  g.rows = H5Lexists(file, "/fracture_rows", H5P_DEFAULT) > 0;
  H5Fclose(file);
  return g;
}

} // namespace

void write_fclib_local(const std::filesystem::path& path, const FclibLocal& p) {
  check(p, path);
  write_via_temporary(path, [&](const std::filesystem::path& tmp) {
    static char comment[] = "Delassus operator H^T M^-1 H, 1/kg";
    fclib_matrix_info minfo{comment, -1.0, -1.0, -1};
    fclib_matrix W{};
    W.m = W.n = 2 * p.contacts;
    W.nzmax = static_cast<int>(p.value.size());
    W.p = data(p.column_start);
    W.i = data(p.row_index);
    W.x = data(p.value);
    W.nz = -1; // compressed columns
    W.info = &minfo;
    fclib_info info{text(p.title), text(p.description), text(p.math_info)};
    fclib_local local{};
    local.W = &W;
    local.mu = data(p.mu);
    local.q = data(p.q);
    local.spacedim = 2;
    local.info = &info;
    std::filesystem::remove(tmp); // FCLib opens an existing file instead of creating it
    if (fclib_write_local(&local, tmp.c_str()) != 1) fail(path, "writing /fclib_local failed");
    if (!p.solution_r.empty()) {
      fclib_solution s{nullptr, data(p.solution_u), data(p.solution_r), nullptr};
      if (fclib_write_solution(&s, tmp.c_str()) != 1) fail(path, "writing /solution failed");
    }
    if (!p.guess_r.empty()) {
      std::vector<double> u(p.guess_r.size(), 0.0);
      fclib_solution g{nullptr, u.data(), data(p.guess_r), nullptr};
      if (fclib_write_guesses(1, &g, tmp.c_str()) != 1) fail(path, "writing /guesses failed");
    }
    if (p.rows) write_rows(tmp, *p.rows, path);
  });
}

FclibLocal read_fclib_local(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) fail(path, "no such file");
  const Groups groups = groups_of(path);
  if (!groups.hdf5) fail(path, "not an HDF5 file");
  if (!groups.local) fail(path, "no /fclib_local problem in it");
  std::unique_ptr<fclib_local, void (*)(fclib_local*)> local(fclib_read_local(path.c_str()),
                                                             fclib_delete_local);
  if (!local || !local->W) fail(path, "no /fclib_local problem in it");
  if (local->spacedim != 2)
    fail(path, "spacedim is " + std::to_string(local->spacedim) + ", expected 2");
  const fclib_matrix& W = *local->W;
  if (W.nz != -1 || W.m != W.n || W.m % 2 != 0)
    fail(path, "W is not a square matrix in compressed columns");
  FclibLocal p;
  p.contacts = W.m / 2;
  p.column_start.assign(W.p, W.p + W.n + 1);
  const int nnz = p.column_start.back();
  p.row_index.assign(W.i, W.i + nnz);
  p.value.assign(W.x, W.x + nnz);
  p.q.assign(local->q, local->q + W.m);
  p.mu.assign(local->mu, local->mu + p.contacts);
  if (local->info != nullptr) {
    if (local->info->title) p.title = local->info->title;
    if (local->info->description) p.description = local->info->description;
    if (local->info->math_info) p.math_info = local->info->math_info;
  }
  if (fclib_solution* s = groups.solution ? fclib_read_solution(path.c_str()) : nullptr) {
    if (s->r) p.solution_r.assign(s->r, s->r + W.m);
    if (s->u) p.solution_u.assign(s->u, s->u + W.m);
    fclib_delete_solutions(s, 1);
  }
  int guesses = 0;
  if (fclib_solution* g = groups.guesses ? fclib_read_guesses(path.c_str(), &guesses) : nullptr) {
    if (guesses > 0 && g[0].r) p.guess_r.assign(g[0].r, g[0].r + W.m);
    fclib_delete_solutions(g, guesses);
  }
  if (groups.rows) {
    p.rows = read_rows(path);
    check_rows(*p.rows, p.contacts, path);
  }
  return p;
}

} // namespace fracture::output
