// The VTK writers, read back with VTK's own XML reader: points, cells and every array survive,
// files are replaced atomically (no temporary left behind), bad input is refused before any
// file is touched, and the .pvd collection lists its frames relative to itself.
#include "fracture/output/vtk_collection.hpp"
#include "fracture/output/vtk_polydata.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include "output/full_disk.hpp"

namespace fracture::output {
namespace {

class VtkWriter : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("fracture_vtk_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  vtkSmartPointer<vtkPolyData> read(const std::filesystem::path& path) {
    vtkNew<vtkXMLPolyDataReader> reader;
    reader->SetFileName(path.string().c_str());
    reader->Update();
    vtkSmartPointer<vtkPolyData> out = reader->GetOutput();
    return out;
  }

  std::size_t files_in_dir() const {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++n;
    return n;
  }

  std::filesystem::path dir_;
};

VtkPolyData two_squares() {
  VtkPolyData data;
  data.kind = VtkCellKind::polygons;
  data.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}};
  data.cells = {{0, 1, 2, 3}, {1, 4, 5, 2}};
  data.cell_data = {{"particle_id", 1, std::vector<std::int64_t>{7, 8}},
                    {"area", 1, std::vector<double>{1.0, 1.25}},
                    {"velocity", 3, std::vector<double>{1, 2, 3, 4, 5, 6}}};
  data.point_data = {{"height", 1, std::vector<double>{0, 0, 1, 1, 0, 1}}};
  return data;
}

TEST_F(VtkWriter, PolygonsWithCellAndPointDataReadBack) {
  const auto path = dir_ / "particles.vtp";
  write_vtp(path, two_squares());
  EXPECT_EQ(files_in_dir(), 1u); // no temporary left
  const auto poly = read(path);
  ASSERT_EQ(poly->GetNumberOfPoints(), 6);
  ASSERT_EQ(poly->GetNumberOfPolys(), 2);
  EXPECT_EQ(poly->GetNumberOfLines(), 0);
  vtkNew<vtkIdList> ids;
  poly->GetCellPoints(1, ids);
  ASSERT_EQ(ids->GetNumberOfIds(), 4);
  EXPECT_EQ(ids->GetId(1), 4);
  double p[3];
  poly->GetPoint(5, p);
  EXPECT_EQ(p[0], 2.0);
  EXPECT_EQ(p[1], 1.0);

  vtkDataArray* id = poly->GetCellData()->GetArray("particle_id");
  ASSERT_NE(id, nullptr);
  EXPECT_EQ(id->GetTuple1(0), 7.0);
  EXPECT_EQ(id->GetTuple1(1), 8.0);
  vtkDataArray* area = poly->GetCellData()->GetArray("area");
  ASSERT_NE(area, nullptr);
  EXPECT_EQ(area->GetTuple1(1), 1.25);
  vtkDataArray* velocity = poly->GetCellData()->GetArray("velocity");
  ASSERT_NE(velocity, nullptr);
  EXPECT_EQ(velocity->GetNumberOfComponents(), 3);
  EXPECT_EQ(velocity->GetComponent(1, 2), 6.0);
  vtkDataArray* height = poly->GetPointData()->GetArray("height");
  ASSERT_NE(height, nullptr);
  EXPECT_EQ(height->GetTuple1(2), 1.0);
}

TEST_F(VtkWriter, LinesWithCellDataReadBack) {
  VtkPolyData data;
  data.kind = VtkCellKind::lines;
  data.points = {{0, 0, 0}, {0, 1, 0}, {3, 0, 0}, {3, 2, 0}};
  data.cells = {{0, 1}, {2, 3}};
  data.cell_data = {{"length", 1, std::vector<double>{1.0, 2.0}},
                    {"area", 1, std::vector<double>{0.01, 0.02}}};
  const auto path = dir_ / "interfaces.vtp";
  write_vtp(path, data);
  const auto poly = read(path);
  ASSERT_EQ(poly->GetNumberOfLines(), 2);
  EXPECT_EQ(poly->GetNumberOfPolys(), 0);
  EXPECT_EQ(poly->GetCellData()->GetArray("length")->GetTuple1(1), 2.0);
  EXPECT_EQ(poly->GetCellData()->GetArray("area")->GetTuple1(0), 0.01);
}

TEST_F(VtkWriter, VerticesReadBack) {
  VtkPolyData data;
  data.kind = VtkCellKind::vertices;
  data.points = {{0.5, 0.25, 0}};
  data.cells = {{0}};
  write_vtp(dir_ / "points.vtp", data);
  EXPECT_EQ(read(dir_ / "points.vtp")->GetNumberOfVerts(), 1);
}

TEST_F(VtkWriter, RewritingReplacesTheFile) {
  const auto path = dir_ / "frame.vtp";
  write_vtp(path, two_squares());
  VtkPolyData one = two_squares();
  one.cells.pop_back();
  for (VtkArray& a : one.cell_data) {
    std::visit([&](auto& v) { v.resize(v.size() / 2); }, a.values);
  }
  write_vtp(path, one);
  EXPECT_EQ(read(path)->GetNumberOfPolys(), 1);
  EXPECT_EQ(files_in_dir(), 1u);
}

TEST_F(VtkWriter, BadInputIsRefusedAndNoFileWritten) {
  VtkPolyData bad = two_squares();
  bad.cell_data[1] = {"area", 1, std::vector<double>{1.0}}; // one tuple for two cells
  EXPECT_THROW(write_vtp(dir_ / "a.vtp", bad), std::invalid_argument);
  bad = two_squares();
  bad.cells[0] = {0, 1, 9, 3}; // no point 9
  EXPECT_THROW(write_vtp(dir_ / "b.vtp", bad), std::invalid_argument);
  bad = two_squares();
  bad.cells[0] = {0, 1}; // a polygon needs 3 points
  EXPECT_THROW(write_vtp(dir_ / "c.vtp", bad), std::invalid_argument);
  bad = two_squares();
  bad.cell_data[2].components = 4; // 6 values are not 4-component tuples
  EXPECT_THROW(write_vtp(dir_ / "d.vtp", bad), std::invalid_argument);
  EXPECT_EQ(files_in_dir(), 0u);
}

// A frame of 20000 squares compresses to well over 4 KiB, so a 4 KiB file-size cap is a disk
// that fills up in the middle of the frame.
VtkPolyData many_squares() {
  VtkPolyData data;
  data.kind = VtkCellKind::polygons;
  std::vector<double> area;
  for (int k = 0; k < 20000; ++k) {
    const double x = 1.37 * k;
    const auto first = static_cast<std::int64_t>(data.points.size());
    data.points.insert(data.points.end(), {{x, 0, 0}, {x + 1, 0.3, 0}, {x + 1, 1, 0}, {x, 1.7, 0}});
    data.cells.push_back({first, first + 1, first + 2, first + 3});
    area.push_back(std::sin(x));
  }
  data.cell_data = {{"area", 1, area}};
  return data;
}

TEST_F(VtkWriter, FullDiskLeavesNoTruncatedFrameAndNamesTheFile) {
  const auto path = dir_ / "particles_000004.vtp";
  write_vtp(path, two_squares());
  const auto before = std::filesystem::file_size(path);
  std::string message;
  {
    testing::FullDisk full(4096);
    try {
      write_vtp(path, many_squares());
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_EQ(std::filesystem::file_size(path), before); // the previous frame, whole
  EXPECT_EQ(read(path)->GetNumberOfPolys(), 2);
  EXPECT_EQ(files_in_dir(), 1u);
  {
    testing::FullDisk full(4096);
    EXPECT_THROW(write_vtp(dir_ / "new.vtp", many_squares()), std::runtime_error);
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "new.vtp"));
}

TEST_F(VtkWriter, UnwritableDirectoryIsAnError) {
  EXPECT_THROW(write_vtp(dir_ / "missing" / "x.vtp", two_squares()), std::exception);
}

TEST_F(VtkWriter, CollectionListsFramesRelativeToItselfWithTimes) {
  std::filesystem::create_directories(dir_ / "frames");
  VtkCollection series(dir_ / "particles.pvd");
  for (int k = 0; k < 3; ++k) {
    const auto frame = dir_ / "frames" / ("particles_" + std::to_string(k) + ".vtp");
    write_vtp(frame, two_squares());
    series.add(0.5 * k, frame);
  }
  EXPECT_EQ(series.size(), 3u);
  std::ifstream in(dir_ / "particles.pvd");
  std::stringstream text;
  text << in.rdbuf();
  const std::string pvd = text.str();
  EXPECT_NE(pvd.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(pvd.find("timestep=\"1\" group=\"\" part=\"0\" file=\"frames/particles_2.vtp\""),
            std::string::npos)
      << pvd;
  EXPECT_EQ(pvd, series.to_string());
  // Every listed file opens.
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(
        read(dir_ / "frames" / ("particles_" + std::to_string(k) + ".vtp"))->GetNumberOfPolys(), 2);
  }
  EXPECT_THROW(series.add(0.25, dir_ / "frames" / "particles_0.vtp"), std::invalid_argument);
}

} // namespace
} // namespace fracture::output
