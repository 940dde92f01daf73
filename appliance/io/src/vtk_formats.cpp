// The VTK-backed format: STL (vtkSTLReader, vtkSTLWriter). VTK reports problems through error events and carries on
// with whatever it has read; an observer collects them and the reader turns them into FileError.
#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "formats.hpp"

#include <vtkAlgorithm.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkIdList.h>
#include <vtkLogger.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkUnsignedCharArray.h>

#include "facebooth/core/log.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <utility>

namespace facebooth::io::detail {

namespace {

// VTK also reports through its process-wide output window, with no object to observe
// (vtkGenericWarningMacro, e.g. vtkDataReader's "Error reading ascii data" for a short block). facebooth::io installs
// an output window that sends VTK's text to the "vtk" logger instead of raw stderr, and that hands warnings and errors
// to the reader running on the same thread.
thread_local std::vector<std::string>* tCapturedVtkMessages = nullptr;

class LoggingOutputWindow : public vtkOutputWindow {
 public:
  static LoggingOutputWindow* New();
  vtkTypeMacro(LoggingOutputWindow, vtkOutputWindow) void DisplayText(const char* text) override {
    if (!text) return;
    std::string t = text;
    while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
    std::replace(t.begin(), t.end(), '\n', ' ');
    const MessageTypes type = GetCurrentMessageType();
    const bool problem =
        type == MESSAGE_TYPE_ERROR || type == MESSAGE_TYPE_WARNING || type == MESSAGE_TYPE_GENERIC_WARNING;
    if (problem && tCapturedVtkMessages) {
      const std::string full = text;
      const auto end = full.find_last_not_of("\n ");
      const auto start = full.rfind('\n', end);
      tCapturedVtkMessages->push_back(full.substr(start == std::string::npos ? 0 : start + 1,
                                                  end - (start == std::string::npos ? 0 : start + 1) + 1));
    }
    if (type == MESSAGE_TYPE_ERROR)
      logger("vtk")->error("{}", t);
    else if (problem)
      logger("vtk")->warn("{}", t);
    else
      logger("vtk")->debug("{}", t);
  }
};
vtkStandardNewMacro(LoggingOutputWindow)

    // Captures VTK output-window problems during its lifetime (one reader call).
    class CaptureVtkMessages {
 public:
  CaptureVtkMessages() {
    static std::once_flag once;
    std::call_once(once, [] {
      vtkNew<LoggingOutputWindow> window;
      vtkOutputWindow::SetInstance(window);
      // vtkLogger would print the same messages on stderr a second time; the window has them.
      vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
    });
    previous_ = tCapturedVtkMessages;
    tCapturedVtkMessages = &messages_;
  }
  ~CaptureVtkMessages() { tCapturedVtkMessages = previous_; }
  CaptureVtkMessages(const CaptureVtkMessages&) = delete;
  CaptureVtkMessages& operator=(const CaptureVtkMessages&) = delete;
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
  std::vector<std::string>* previous_ = nullptr;
};

// Collects the messages of VTK error events on an algorithm and its executive (which would
// otherwise print them on stderr).
class VtkErrors {
 public:
  explicit VtkErrors(vtkAlgorithm* algorithm) {
    callback_->SetClientData(this);
    callback_->SetCallback([](vtkObject*, unsigned long, void* self, void* message) {
      auto* errors = static_cast<VtkErrors*>(self);
      if (errors->first_.empty() && message) errors->first_ = static_cast<const char*>(message);
      ++errors->count_;
    });
    algorithm->AddObserver(vtkCommand::ErrorEvent, callback_);
    algorithm->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, callback_);
    warningCallback_->SetClientData(this);
    warningCallback_->SetCallback([](vtkObject*, unsigned long, void* self, void* message) {
      if (message) static_cast<VtkErrors*>(self)->warnings_.push_back(lastLine(static_cast<const char*>(message)));
    });
    algorithm->AddObserver(vtkCommand::WarningEvent, warningCallback_);
  }
  // VTK warnings on the reader object, for ReadReport.
  const std::vector<std::string>& warnings() const { return warnings_; }
  bool any() const { return count_ > 0; }
  // The first error, reduced to its last line (VTK prefixes source file and object address).
  std::string message() const { return lastLine(first_); }

 private:
  static std::string lastLine(std::string m) {
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    if (const auto nl = m.rfind('\n'); nl != std::string::npos) m = m.substr(nl + 1);
    if (const auto colon = m.find("): "); colon != std::string::npos) m = m.substr(colon + 3);
    return m;
  }

  vtkNew<vtkCallbackCommand> callback_;
  vtkNew<vtkCallbackCommand> warningCallback_;
  std::vector<std::string> warnings_;
  std::string first_;
  int count_ = 0;
};

// Triangles of a vtkPolyData's polygons (fan-triangulated) and triangle strips.
MatX3i trianglesOf(vtkPolyData* pd, std::vector<std::string>& warnings) {
  std::vector<int> tri;
  vtkNew<vtkIdList> ids;
  std::vector<int> poly;
  vtkCellArray* polys = pd->GetPolys();
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    poly.assign(ids->GetNumberOfIds(), 0);
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k)
      poly[static_cast<std::size_t>(k)] = static_cast<int>(ids->GetId(k));
    fanTriangulate(poly, tri);
  }
  vtkCellArray* strips = pd->GetStrips();
  for (strips->InitTraversal(); strips->GetNextCell(ids);)
    for (vtkIdType k = 2; k < ids->GetNumberOfIds(); ++k) {
      // Every other triangle of a strip is flipped to keep one orientation.
      const bool odd = (k % 2) == 1;
      tri.push_back(static_cast<int>(ids->GetId(odd ? k - 1 : k - 2)));
      tri.push_back(static_cast<int>(ids->GetId(odd ? k - 2 : k - 1)));
      tri.push_back(static_cast<int>(ids->GetId(k)));
    }
  if (pd->GetNumberOfLines() > 0 || pd->GetNumberOfVerts() > 0)
    warnings.push_back("ignored " + std::to_string(pd->GetNumberOfLines() + pd->GetNumberOfVerts()) +
                       " line/vertex cells (not surface)");
  return Eigen::Map<MatX3i>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
}

MatX3d pointsOf(vtkPolyData* pd) {
  const vtkIdType n = pd->GetNumberOfPoints();
  MatX3d V(n, 3);
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    pd->GetPoint(i, p);
    V.row(i) << p[0], p[1], p[2];
  }
  return V;
}

}  // namespace

ParsedMesh readStl(const fs::path& path) {
  const std::string bytes = readFileBytes(path);
  ParsedMesh out;
  // Decide binary vs ascii by size first: a binary STL is exactly 84 + 50·n bytes, and its
  // 80-byte header may itself start with "solid" (SolidWorks does that).
  bool binary = false;
  std::uint32_t declared = 0;
  if (bytes.size() >= 84) {
    std::memcpy(&declared, bytes.data() + 80, 4);
    binary = 84 + 50ull * declared == bytes.size();
  }
  const bool solid = bytes.rfind("solid", 0) == 0;
  if (!binary) {
    if (!solid) {
      const std::uint64_t expected = 84 + 50ull * declared;
      const std::string sizes = "its binary header declares " + std::to_string(declared) + " triangles (" +
                                std::to_string(expected) + " bytes), the file has " + std::to_string(bytes.size()) +
                                " bytes";
      // A file at least half the declared size is a cut-off STL; far smaller, most likely another
      // kind of file (the "count" is then four arbitrary bytes).
      if (bytes.size() >= 84 && expected > bytes.size() && 2 * bytes.size() >= expected)
        throw FileError(path, "truncated binary STL: " + sizes);
      throw FileError(path, bytes.size() < 84 ? "not an STL file (too short for a binary STL, no 'solid' keyword)"
                                              : "not an STL file (no 'solid' keyword, and " + sizes + ")");
    }
    if (bytes.find("facet") == std::string::npos && bytes.size() >= 84 && 84 + 50ull * declared > bytes.size())
      throw FileError(path, "truncated binary STL: the header declares " + std::to_string(declared) +
                                " triangles, the file has " + std::to_string(bytes.size()) + " bytes");
    if (bytes.find('\0') != std::string::npos && bytes.find("facet") == std::string::npos)
      throw FileError(path, "not an ASCII STL (binary data after 'solid'), and not a complete binary STL either");
  }
  out.format = binary ? "STL binary" : "STL ascii";

  CaptureVtkMessages global;
  vtkNew<vtkSTLReader> reader;
  VtkErrors errors(reader);
  reader->SetFileName(path.c_str());
  reader->MergingOn();  // weld: one vertex per distinct position (STL stores each triangle's corners)
  reader->Update();
  if (errors.any()) throw FileError(path, "VTK STL reader: " + errors.message());
  if (!global.messages().empty()) throw FileError(path, "VTK STL reader: " + global.messages().front());
  for (const std::string& w : errors.warnings()) out.warnings.push_back("VTK STL reader: " + w);
  vtkPolyData* pd = reader->GetOutput();
  out.mesh.V = pointsOf(pd);
  out.mesh.F = trianglesOf(pd, out.warnings);
  if (binary && static_cast<std::uint64_t>(out.mesh.F.rows()) < declared)
    out.warnings.push_back("the STL reader dropped " + std::to_string(declared - out.mesh.F.rows()) +
                           " triangles that were degenerate after welding");
  return out;
}

void writeStl(const fs::path& path, const Mesh& mesh) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) points->SetPoint(i, mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
  vtkNew<vtkCellArray> cells;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const vtkIdType ids[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    cells->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetPolys(cells);
  writeAtomically(path, [&](const fs::path& temporary) {
    vtkNew<vtkSTLWriter> writer;
    VtkErrors errors(writer);
    writer->SetInputData(pd);
    writer->SetFileName(temporary.c_str());
    writer->SetFileTypeToBinary();
    writer->SetHeader("facebooth::io binary STL, millimetres");
    if (!writer->Write() || errors.any())
      throw FileError(path, "VTK STL writer failed" + (errors.any() ? ": " + errors.message() : std::string()));
  });
}

}  // namespace facebooth::io::detail
