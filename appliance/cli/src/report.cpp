// `facebooth report SCAN_DIR --edited OUT_DIR --out report.pdf [--png DIR] [--patient NAME] [--session ID]`: the
// consultation report, a two-page A4 PDF drawn with cairo: page 1 the header, front and three-quarter before/after
// renders, the displacement heat map with its colour bar, the edit list and the region figures; page 2 the
// measurement table (before, after, delta, +/- 1 SD, units). Both pages carry the disclaimer.
#include "commands.hpp"
#include "face_views.hpp"
#include "measure_table.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/measure/heat_map.hpp"
#include "facebooth/render/render.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <cmath>
#include <ctime>
#include <iostream>
#include <memory>

namespace facebooth::cli {
namespace {

using nlohmann::json;

constexpr double kPageW = 595.276, kPageH = 841.890;  // A4 in PostScript points
constexpr double kMargin = 40;
constexpr const char* kDisclaimer =
    "A simulation, not a promised outcome. The edited face is a computer model of a possible change; real results "
    "depend on anatomy, healing and technique.";

struct ReportData {
  MeasureResult m;
  std::string patient, session, date;
  cv::Mat frontBefore, frontAfter, threeQBefore, threeQAfter, heat, colourBar;
  double heatRangeMm = 0;
};

// An RGB cv::Mat as a cairo image surface (CAIRO_FORMAT_RGB24: native-endian 0x00RRGGBB words).
std::shared_ptr<cairo_surface_t> toSurface(const cv::Mat& rgb) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, rgb.cols, rgb.rows);
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS)
    throw SolverError(std::string("cairo could not make an image surface: ") +
                      cairo_status_to_string(cairo_surface_status(s)));
  cairo_surface_flush(s);
  unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  for (int y = 0; y < rgb.rows; ++y) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + y * stride);
    const cv::Vec3b* src = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < rgb.cols; ++x)
      row[x] = (std::uint32_t{src[x][0]} << 16) | (std::uint32_t{src[x][1]} << 8) | std::uint32_t{src[x][2]};
  }
  cairo_surface_mark_dirty(s);
  return {s, cairo_surface_destroy};
}

// Draws `image` into the box (x, y, w, h) (points), keeping its aspect, centred; returns the drawn height.
double drawImage(cairo_t* cr, const cv::Mat& image, double x, double y, double w, double h) {
  const auto s = toSurface(image);
  const double scale = std::min(w / image.cols, h / image.rows);
  const double dw = image.cols * scale, dh = image.rows * scale;
  cairo_save(cr);
  cairo_translate(cr, x + (w - dw) / 2, y);
  cairo_scale(cr, scale, scale);
  cairo_set_source_surface(cr, s.get(), 0, 0);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_save(cr);
  cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
  cairo_set_line_width(cr, 0.5);
  cairo_rectangle(cr, x + (w - dw) / 2, y, dw, dh);
  cairo_stroke(cr);
  cairo_restore(cr);
  return dh;
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold = false,
          double grey = 0.1) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_set_source_rgb(cr, grey, grey, grey);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

// s, shortened with "..." until it fits `width` points at `size` (the report's note column).
std::string fitWidth(cairo_t* cr, std::string s, double size, double width) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  const auto fits = [&](const std::string& t) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, t.c_str(), &e);
    return e.x_advance <= width;
  };
  if (fits(s)) return s;
  while (!s.empty() && !fits(s + "...")) {
    s.pop_back();
    while (!s.empty() && (static_cast<unsigned char>(s.back()) & 0xC0) == 0x80) s.pop_back();  // whole UTF-8 chars
    if (!s.empty() && (static_cast<unsigned char>(s.back()) & 0x80)) s.pop_back();
  }
  return s + "...";
}

// Right-aligned text ending at x.
void textRight(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  text(cr, x - e.x_advance, y, s, size, bold);
}

// Text wrapped at `width` points; returns the y after the last line.
double paragraph(cairo_t* cr, double x, double y, double width, const std::string& s, double size, bool bold = false,
                 double grey = 0.1) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  std::string line, word;
  const auto flush = [&] {
    text(cr, x, y, line, size, bold, grey);
    y += size * 1.3;
    line.clear();
  };
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i < s.size() && s[i] != ' ') {
      word += s[i];
      continue;
    }
    const std::string candidate = line.empty() ? word : line + " " + word;
    cairo_text_extents_t e;
    cairo_text_extents(cr, candidate.c_str(), &e);
    if (e.x_advance > width && !line.empty()) {
      flush();
      line = word;
    } else {
      line = candidate;
    }
    word.clear();
  }
  if (!line.empty()) flush();
  return y;
}

void footer(cairo_t* cr, const ReportData& d, int page) {
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 0.5);
  cairo_move_to(cr, kMargin, kPageH - 62);
  cairo_line_to(cr, kPageW - kMargin, kPageH - 62);
  cairo_stroke(cr);
  paragraph(cr, kMargin, kPageH - 48, kPageW - 2 * kMargin, kDisclaimer, 8.5, true, 0.05);
  text(cr, kMargin, kPageH - 22,
       "facebooth " FACEBOOTH_VERSION "  |  " + d.patient + "  |  session " + d.session + "  |  " + d.date, 7, false,
       0.4);
  textRight(cr, kPageW - kMargin, kPageH - 22, "page " + std::to_string(page) + " of 2", 7);
}

std::string sliderText(const json& e) {
  const double v = e.value("value", 0.0);
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s.%s = %+.2f %s", e.value("control", "?").c_str(), e.value("slider", "?").c_str(),
                v, e.value("unit", "").c_str());
  return buf;
}

void pageOne(cairo_t* cr, const ReportData& d) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  text(cr, kMargin, 58, "Facial simulation consultation report", 18, true);
  text(cr, kMargin, 78, "Patient: " + d.patient + "     Session: " + d.session + "     Date: " + d.date, 10);
  text(cr, kMargin, 92, "Booth software: facebooth " FACEBOOTH_VERSION "     Scan: " + d.m.scanDir.filename().string() +
                            "     Edit: " + d.m.editedDir.filename().string(), 8, false, 0.35);

  const double colW = (kPageW - 2 * kMargin - 20) / 3, imgH = colW * 560.0 / 480.0;
  double y = 108;
  text(cr, kMargin, y + 10, "Front: before / after (the scan's colours); right: the change as a heat map", 9, true);
  y += 16;
  drawImage(cr, d.frontBefore, kMargin, y, colW, imgH);
  drawImage(cr, d.frontAfter, kMargin + colW + 10, y, colW, imgH);
  drawImage(cr, d.heat, kMargin + 2 * (colW + 10), y, colW, imgH);
  const double barH = drawImage(cr, d.colourBar, kMargin + 2 * (colW + 10), y + imgH + 4, colW, 60);
  y += imgH + 4 + barH + 14;
  text(cr, kMargin, y, "Three-quarter view: before / after (shape alone, clay)", 9, true);
  y += 6;
  drawImage(cr, d.threeQBefore, kMargin, y, colW, imgH);
  drawImage(cr, d.threeQAfter, kMargin + colW + 10, y, colW, imgH);

  // The edit list and the region figures in the third column.
  const double x3 = kMargin + 2 * (colW + 10);
  double ty = y + 12;
  text(cr, x3, ty, "Edits (slider values)", 10, true);
  ty += 15;
  if (d.m.edits.empty()) {
    ty = paragraph(cr, x3, ty, colW, "none (the edit list is empty or missing)", 8.5);
  }
  for (const json& e : d.m.edits) {
    text(cr, x3, ty, sliderText(e), 8.5);
    ty += 12;
  }
  ty += 10;
  text(cr, x3, ty, "Edited region", 10, true);
  ty += 14;
  const measure::RegionFigures& f = d.m.region;
  char buf[160];
  const auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    text(cr, x3, ty, buf, 8.5);
    ty += 12;
  };
  line("%d vertices moved", f.vertexCount);
  line("area %.2f -> %.2f cm\u00b2", f.areaBeforeCm2, f.areaAfterCm2);
  line("area change %+.3f cm\u00b2", f.areaChangeCm2);
  const auto pm = [&](const char* key) {
    const auto it = d.m.regionUncertainty.find(key);
    return it == d.m.regionUncertainty.end() ? std::nan("") : it->second;
  };
  if (std::isfinite(pm("volume_ml"))) line("volume %+.3f \u00b1 %.3f ml", f.volumeMl, pm("volume_ml"));
  else line("volume %+.3f ml", f.volumeMl);
  line("max displacement %.2f mm", f.maxDisplacementMm);
  line("mean displacement %.2f mm", f.meanDisplacementMm);
  if (d.m.perControl.size() > 1 || (d.m.perControl.size() == 1 && d.m.perControl[0].figures.vertexCount > 0)) {
    ty += 4;
    text(cr, x3, ty, "Per control (its region)", 9, true);
    ty += 12;
    for (const ControlFigures& c : d.m.perControl)
      line("%s: %+.3f ml, max %.2f mm", c.control.c_str(), c.figures.volumeMl, c.figures.maxDisplacementMm);
  }
  ty += 4;
  paragraph(cr, x3, ty, colW,
            "Volume: signed, between the scan and the edited surface over the moved vertices (+ = outward); per "
            "control over its own region (regions may overlap: they need not add up). Heat map: normal "
            "displacement, blue inward, red outward.",
            7, false, 0.35);
  footer(cr, d, 1);
}

void pageTwo(cairo_t* cr, const ReportData& d) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  text(cr, kMargin, 58, "Measurements before and after the simulated edit", 14, true);
  const std::string uncertainty =
      d.m.uncertaintySource.empty()
          ? "+/- (1 SD): not known for this scan: no measurement-spread file (repeated scans of this face) was given."
          : "\u00b1 = 1 SD: the booth's repeat measurements of this face (" + d.m.uncertaintySource + ") combined "
            "with the doubt of this scan's landmarks (from their confidences: points seen by one camera or placed "
            "over a hole count more); \u0394\u00b1 = 1 SD of the change under this edit list" +
                (d.m.editUncertaintyNote.empty() ? std::string(".") : " (" + d.m.editUncertaintyNote + ").");
  double y = paragraph(cr, kMargin, 74, kPageW - 2 * kMargin, uncertainty, 8, false, 0.3);
  y += 6;
  const double xUnit = 195, xBefore = 270, xAfter = 320, xDelta = 370, xPm = 410, xDpm = 450, xNote = 458;
  const auto header = [&] {
    text(cr, kMargin, y, "measurement", 8, true);
    text(cr, xUnit, y, "unit", 8, true);
    textRight(cr, xBefore, y, "before", 8, true);
    textRight(cr, xAfter, y, "after", 8, true);
    textRight(cr, xDelta, y, "\u0394", 8, true);
    textRight(cr, xPm, y, "\u00b1", 8, true);
    textRight(cr, xDpm, y, "\u0394\u00b1", 8, true);
    text(cr, xNote, y, "note", 8, true);
    y += 4;
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 0.6);
    cairo_move_to(cr, kMargin, y);
    cairo_line_to(cr, kPageW - kMargin, y);
    cairo_stroke(cr);
    y += 10;
  };
  header();
  const double rowH = 14.2;
  for (std::size_t i = 0; i < d.m.before.size(); ++i) {
    const measure::Measurement& b = d.m.before[i];
    const measure::Measurement& a = d.m.after[i];
    if (i % 2 == 0) {
      cairo_set_source_rgb(cr, 0.95, 0.95, 0.95);
      cairo_rectangle(cr, kMargin, y - 9.5, kPageW - 2 * kMargin, rowH);
      cairo_fill(cr);
    }
    const int dec = unitDecimals(b.unit);
    const double before = b.valid ? b.value : std::nan("");
    const double after = a.valid ? a.value : std::nan("");
    const double delta = b.valid && a.valid ? after - before : std::nan("");
    text(cr, kMargin, y, b.name, 7.5);
    text(cr, xUnit, y, b.unit, 7.5);
    textRight(cr, xBefore, y, formatValue(before, dec), 7.5);
    textRight(cr, xAfter, y, formatValue(after, dec), 7.5);
    // A change below the printed precision is printed as an unsigned 0; a visible one with its sign, in bold.
    const bool visible = std::isfinite(delta) && std::abs(delta) >= 0.5 * std::pow(10.0, -dec);
    std::string ds = std::isfinite(delta) && !visible ? formatValue(0.0, dec) : formatValue(delta, dec);
    if (visible && delta > 0) ds = "+" + ds;
    textRight(cr, xDelta, y, ds, 7.5, visible);
    textRight(cr, xPm, y, formatValue(d.m.uncertainty[i], dec), 7.5);
    textRight(cr, xDpm, y, formatValue(d.m.deltaUncertainty[i], dec), 7.5);
    std::string note = !b.valid ? b.reason : (!a.valid ? "after: " + a.reason : "");
    text(cr, xNote, y, fitWidth(cr, note, 6.5, kPageW - kMargin - xNote), 6.5, false, 0.4);
    y += rowH;
  }
  y += 6;
  paragraph(cr, kMargin, y, kPageW - 2 * kMargin,
            "All values in the scan's face frame (x right to left, y up, z forward, origin at the nasion); definitions "
            "and literature references: `facebooth measure --json` and appliance/measure/README.md. Before = the "
            "scan, after = the edited mesh with the landmarks carried by the edit; \u0394 = after - before "
            "(bold where it shows at the printed precision). "
            "'-' = not measurable on this scan (the note says why).",
            7, false, 0.35);
  footer(cr, d, 2);
}

}  // namespace

int runReport(const ReportOptions& opt, const GlobalOptions& global) {
  const std::filesystem::path out = opt.out;
  if (out.extension() != ".pdf") throw InvalidInputError("--out must name a .pdf file, got '" + opt.out + "'");
  const std::filesystem::path outDir = out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(outDir))
    throw FileError(outDir, "does not exist (the folder of --out report.pdf)");

  ReportData d;
  d.patient = opt.patient.empty() ? "(not given)" : opt.patient;
  d.session = opt.session.empty() ? "(not given)" : opt.session;
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  d.date = date;
  d.m = computeMeasurements({opt.scan, opt.edited, opt.spread, opt.preset});
  if (!global.quiet) std::cerr << "  report: measured, rendering the views\n";

  const landmarks::FaceFrame& frame = d.m.set.frame;
  const int w = 480, h = 560;
  const auto view = [&](const Mesh& mesh, double yaw, render::Shading shading, const std::string& title,
                        const MatX3u8& colours = {}) {
    const calib::DeviceModel cam = faceCamera(frame, Eigen::Vector3d(0, -30, 0), 420.0, yaw, 0, w, h, 26.0);
    render::Rendering r = render::renderMesh(
        mesh, cam, {.shading = shading, .vertexColours = colours, .ambient = 0.45, .diffuse = 0.6});
    caption(r.image, title);
    return r.image;
  };
  const render::Shading natural = naturalShading(d.m.original);
  d.frontBefore = view(d.m.original, 0, natural, "before");
  d.frontAfter = view(d.m.edited, 0, natural, "after");
  d.threeQBefore = view(d.m.original, -40, render::Shading::Clay, "before");
  d.threeQAfter = view(d.m.edited, -40, render::Shading::Clay, "after");
  d.heatRangeMm = measure::niceRange(d.m.normalDisplacement);
  d.heat = view(d.m.original, 0, render::Shading::VertexColour, "change",
                measure::heatMapColours(d.m.normalDisplacement, d.heatRangeMm));
  d.colourBar = measure::colourBar(d.heatRangeMm, {.widthPx = 320, .heightPx = 80, .caption = "mm: blue in, red out"});

  // PNG pages first in memory (150 dpi), so that nothing is written when drawing fails.
  std::vector<std::shared_ptr<cairo_surface_t>> pngs;
  if (!opt.png.empty()) {
    const double dpi = 150, s = dpi / 72.0;
    for (int page = 1; page <= 2; ++page) {
      std::shared_ptr<cairo_surface_t> surface(
          cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(std::lround(kPageW * s)),
                                     static_cast<int>(std::lround(kPageH * s))),
          cairo_surface_destroy);
      cairo_t* cr = cairo_create(surface.get());
      cairo_scale(cr, s, s);
      page == 1 ? pageOne(cr, d) : pageTwo(cr, d);
      const cairo_status_t st = cairo_status(cr);
      cairo_destroy(cr);
      if (st != CAIRO_STATUS_SUCCESS)
        throw SolverError("cairo failed drawing PNG page " + std::to_string(page) + ": " + cairo_status_to_string(st));
      pngs.push_back(surface);
    }
  }

  io::writeAtomically(out, [&](const std::filesystem::path& tmp) {
    cairo_surface_t* pdf = cairo_pdf_surface_create(tmp.c_str(), kPageW, kPageH);
    cairo_pdf_surface_set_metadata(pdf, CAIRO_PDF_METADATA_TITLE, "facebooth consultation report");
    cairo_pdf_surface_set_metadata(pdf, CAIRO_PDF_METADATA_CREATOR, "facebooth " FACEBOOTH_VERSION);
    cairo_t* cr = cairo_create(pdf);
    pageOne(cr, d);
    cairo_show_page(cr);
    pageTwo(cr, d);
    cairo_show_page(cr);
    const cairo_status_t st = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(pdf);
    const cairo_status_t sst = cairo_surface_status(pdf);
    cairo_surface_destroy(pdf);
    if (st != CAIRO_STATUS_SUCCESS || sst != CAIRO_STATUS_SUCCESS)
      throw FileError(out, std::string("could not be written by cairo: ") +
                               cairo_status_to_string(st != CAIRO_STATUS_SUCCESS ? st : sst));
  });
  if (!opt.png.empty()) {
    std::filesystem::create_directories(opt.png);
    for (std::size_t i = 0; i < pngs.size(); ++i) {
      const std::filesystem::path target = std::filesystem::path(opt.png) / ("page-" + std::to_string(i + 1) + ".png");
      io::writeAtomically(target, [&](const std::filesystem::path& tmp) {
        const cairo_status_t st = cairo_surface_write_to_png(pngs[i].get(), tmp.c_str());
        if (st != CAIRO_STATUS_SUCCESS)
          throw FileError(target, std::string("could not be written: ") + cairo_status_to_string(st));
      });
    }
  }
  if (!opt.table.empty())
    io::writeAtomically(opt.table, [&](std::ostream& f) { f << measurementsJson(d.m).dump(2) << "\n"; });
  if (!global.quiet) {
    std::cout << "report written to " << opt.out << " (2 pages)\n";
    if (!opt.png.empty()) std::cout << "  pages as PNG in " << opt.png << "\n";
  }
  return 0;
}


void addReportCommand(CLI::App& app, const GlobalOptions& global, Command* run) {
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report", "The consultation report of an edit: a 2-page A4 PDF (renders before/after, heat map, measurement "
                "table with +/-, edit list, disclaimer), optionally also as PNG pages");
  cmd->add_option("scan", opt->scan, "Scan folder with landmarks.json")->required();
  cmd->add_option("--edited", opt->edited, "The OUT_DIR of `facebooth edit` on this scan")->required();
  cmd->add_option("--out", opt->out, "The PDF to write (its folder must exist; written atomically)")->required();
  cmd->add_option("--png", opt->png, "Also write the pages as DIR/page-1.png, page-2.png (150 dpi)");
  cmd->add_option("--patient", opt->patient, "Patient name for the header");
  cmd->add_option("--session", opt->session, "Session id for the header");
  cmd->add_option("--spread", opt->spread, "Measurement-spread JSON for the +/- column (see `facebooth measure`)");
  cmd->add_option("--preset", opt->preset,
                  "The region preset JSON the edit used (default: the built-in one), for the figures per control");
  cmd->callback([run, opt, &global] { *run = [opt, &global] { return runReport(*opt, global); }; });
}

}  // namespace facebooth::cli
