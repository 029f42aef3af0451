#include "metering/io/Hdf5Writer.hpp"

#include <H5Cpp.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

namespace seeddem::metering {

namespace {

namespace fs = std::filesystem;

// Positions and velocities are written straight from the caller's arrays:
// this relies on Eigen storing a Vector3d as three packed doubles.
static_assert(sizeof(dem::Vec3) == 3 * sizeof(double), "Vec3 must be 3 packed doubles");

// Chunking. Body series: whole frames per chunk, aiming at >= 64 KiB per
// chunk (one frame when N >= ~2700) so small systems do not end up with
// millions of tiny chunks. Contacts: 4096 rows per chunk (~96 KiB for the
// force columns). Per-frame scalars: 1024 frames (8 KiB) per chunk.
constexpr hsize_t kBodyChunkTargetBytes = 64 * 1024;
constexpr hsize_t kMaxFramesPerChunk = 1024;
constexpr hsize_t kContactChunkRows = 4096;
constexpr hsize_t kScalarChunkFrames = 1024;

/// Silences HDF5's automatic error-stack printing while a writer call runs;
/// failures surface as exceptions with our own messages instead. Restores
/// the previous handler so other HDF5 users in the process are unaffected.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

H5::StrType utf8StringType() {
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  return t;
}

void writeStringAttribute(H5::H5Object& obj, const std::string& name, const std::string& value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  const H5::StrType t = utf8StringType();
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  a.write(t, value);
}

void labelDataset(H5::DataSet& ds, const char* units, const char* description) {
  writeStringAttribute(ds, "units", units);
  writeStringAttribute(ds, "description", description);
}

/// Creates a chunked dataset of shape (0, inner...) with an unlimited first
/// dimension.
H5::DataSet createSeries(H5::Group& g, const char* name, const H5::PredType& file_type,
                         std::vector<hsize_t> inner, hsize_t chunk_rows, const char* units,
                         const char* description) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{chunk_rows};
  for (hsize_t d : inner) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const H5::DataSpace space(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  H5::DSetCreatPropList plist;
  plist.setChunk(static_cast<int>(chunk.size()), chunk.data());
  H5::DataSet ds = g.createDataSet(name, file_type, space, plist);
  labelDataset(ds, units, description);
  return ds;
}

/// Appends `rows` rows from a contiguous buffer to a series whose current
/// first dimension is `at`. One extend + one hyperslab write, whatever N is.
void appendRows(H5::DataSet& ds, hsize_t at, hsize_t rows, const void* buf,
                const H5::PredType& mem_type) {
  if (rows == 0) return;
  H5::DataSpace fspace = ds.getSpace();
  const int rank = fspace.getSimpleExtentNdims();
  std::array<hsize_t, 3> dims{}, start{}, count{};
  fspace.getSimpleExtentDims(dims.data());
  dims[0] = at + rows;
  ds.extend(dims.data());
  fspace = ds.getSpace();
  start[0] = at;
  count = dims;
  count[0] = rows;
  fspace.selectHyperslab(H5S_SELECT_SET, count.data(), start.data());
  const H5::DataSpace mspace(rank, count.data());
  ds.write(buf, mem_type, mspace, fspace);
}

/// Cheap checks that need no file to be created: `p` is not a directory and
/// its parent directory exists.
void checkTarget(const std::string& p) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    throw dem::InputError("cannot create output file '" + p + "': it is a directory");
  }
  fs::path parent = fs::path(p).parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent, ec)) {
    throw dem::InputError("cannot create output file '" + p + "': '" + parent.string() +
                          (fs::exists(parent, ec) ? "' is not a directory" : "' does not exist"));
  }
}

/// After HDF5 failed to create `p`: the operating system's reason, found by
/// opening it the plain way (a file created by this probe is removed again).
/// Not done up front because creating then truncating a file makes ext4
/// write the whole file back synchronously when it is closed.
std::string osReason(const std::string& p) {
  std::error_code ec;
  const bool existed = fs::exists(p, ec);
  std::FILE* f = std::fopen(p.c_str(), "ab");
  if (f == nullptr) return std::strerror(errno);
  std::fclose(f);
  if (!existed) fs::remove(p, ec);
  return {};
}

std::string xmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

/// Shortest decimal text that reads back as the same double.
std::string exactDouble(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

constexpr const char* kXdmfHeader =
    "<?xml version=\"1.0\" ?>\n"
    "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    "<Xdmf Version=\"3.0\">\n"
    "  <Domain>\n"
    "    <Grid Name=\"bodies\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
constexpr const char* kXdmfFooter =
    "    </Grid>\n"
    "  </Domain>\n"
    "</Xdmf>\n";

/// "dir/run.partial.h5" for "dir/run.h5" (and "run.partial" for "run").
std::string partialName(const std::string& p) {
  fs::path f(p);
  const std::string ext = f.extension().string();
  f.replace_extension();
  return f.string() + ".partial" + ext;
}

}  // namespace

struct Hdf5Writer::Impl {
  std::string path, xmf_path;  ///< final names
  std::string part_path, xmf_part;  ///< where the files are written until close()
  std::string h5_ref;        ///< XML-escaped file name of the partial .h5, relative to the .xmf
  std::string h5_ref_final;  ///< the same for the final .h5
  OutputOptions opt;
  hsize_t n = 0;
  hsize_t t = 0;        ///< frames written
  hsize_t m_total = 0;  ///< contact rows written
  bool open = false;

  // optional: H5File has no proper copy assignment, so construct in place.
  std::optional<H5::H5File> file;
  H5::DataSet time, pos, vel, omega, quat, ekin, epot;
  H5::DataSet c_offset, c_count, c_a, c_b, c_overlap, c_fn, c_ft;

  // Reused staging buffers (no allocation per frame once warmed up).
  std::vector<double> quat_buf, overlap_buf, fn_buf, ft_buf;
  std::vector<int32_t> a_buf, b_buf;

  std::vector<double> times;  ///< for the final .xmf rewrite
  std::fstream xmf;
  std::streamoff xmf_footer_at = 0;

  ~Impl() {
    try {
      close(false);
    } catch (const std::exception& e) {
      std::cerr << "seeddem: error while closing output '" << path << "': " << e.what() << '\n';
    }
  }

  [[noreturn]] void ioFailure(const char* what, const H5::Exception& e) const {
    throw std::runtime_error("HDF5 output '" + path + "': " + what + " failed (" +
                             e.getDetailMsg() + ")");
  }

  void createLayout(std::span<const double> radius, std::span<const int> body_template) {
    const hsize_t frame_bytes = n * 3 * sizeof(double);
    const hsize_t body_chunk =
        std::clamp<hsize_t>(kBodyChunkTargetBytes / frame_bytes, 1, kMaxFramesPerChunk);
    const auto& F64 = H5::PredType::IEEE_F64LE;

    writeStringAttribute(*file, "format", kFormatName);
    {
      H5::Attribute a =
          file->createAttribute("format_version", H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
      const long long v = kFormatVersion;
      a.write(H5::PredType::NATIVE_LLONG, &v);
    }

    H5::Group root = file->openGroup("/");
    time = createSeries(root, "time", F64, {}, kScalarChunkFrames, "s", "simulation time of each frame");

    H5::Group bodies = file->createGroup("bodies");
    pos = createSeries(bodies, "position", F64, {n, 3}, body_chunk, "m",
                       "centre of mass, world frame (frame, body, xyz)");
    vel = createSeries(bodies, "velocity", F64, {n, 3}, body_chunk, "m/s",
                       "centre-of-mass velocity, world frame (frame, body, xyz)");
    omega = createSeries(bodies, "angular_velocity", F64, {n, 3}, body_chunk, "rad/s",
                         "angular velocity, world frame (frame, body, xyz)");
    quat = createSeries(bodies, "orientation", F64, {n, 4}, body_chunk, "1",
                        "unit quaternion body -> world (frame, body, wxyz)");
    {
      const hsize_t dims[1] = {n};
      H5::DataSet r = bodies.createDataSet("radius", F64, H5::DataSpace(1, dims));
      r.write(radius.data(), H5::PredType::NATIVE_DOUBLE);
      labelDataset(r, "m", "display radius (volume-equivalent sphere) per body");
      H5::DataSet tp = bodies.createDataSet("template", H5::PredType::STD_I32LE, H5::DataSpace(1, dims));
      tp.write(body_template.data(), H5::PredType::NATIVE_INT);
      labelDataset(tp, "1", "clump template index per body");
    }

    if (opt.contacts) {
      H5::Group c = file->createGroup("contacts");
      const auto& I64 = H5::PredType::STD_I64LE;
      const auto& I32 = H5::PredType::STD_I32LE;
      c_offset = createSeries(c, "offset", I64, {}, kScalarChunkFrames, "1",
                              "first contact row of each frame");
      c_count = createSeries(c, "count", I64, {}, kScalarChunkFrames, "1",
                             "number of contact rows of each frame");
      c_a = createSeries(c, "body_a", I32, {}, kContactChunkRows, "1",
                         "body index; wall k is -1-k");
      c_b = createSeries(c, "body_b", I32, {}, kContactChunkRows, "1",
                         "body index; wall k is -1-k");
      c_overlap = createSeries(c, "overlap", F64, {}, kContactChunkRows, "m", "normal overlap");
      c_fn = createSeries(c, "normal_force", F64, {3}, kContactChunkRows, "N",
                          "normal contact force on body_a, world frame");
      c_ft = createSeries(c, "tangential_force", F64, {3}, kContactChunkRows, "N",
                          "tangential contact force on body_a, world frame");
    }

    H5::Group energy = file->createGroup("energy");
    ekin = createSeries(energy, "kinetic", F64, {}, kScalarChunkFrames, "J",
                        "translational + rotational kinetic energy");
    epot = createSeries(energy, "potential", F64, {}, kScalarChunkFrames, "J",
                        "gravitational potential energy, zero at the origin");
  }

  // --- XDMF ---------------------------------------------------------------

  /// `rows` = the first dimension the HDF5 series has when this text is read.
  void appendSlab(std::string& s, const char* dataset, hsize_t frame, hsize_t rows, const std::string& ref) const {
    const std::string ns = std::to_string(n);
    s += "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"1 " + ns + " 3\" Type=\"HyperSlab\">\n";
    s += "            <DataItem Dimensions=\"3 3\" NumberType=\"Int\" Format=\"XML\">" +
         std::to_string(frame) + " 0 0  1 1 1  1 " + ns + " 3</DataItem>\n";
    s += "            <DataItem Dimensions=\"" + std::to_string(rows) + " " + ns +
         " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + ref + ":/bodies/" + dataset +
         "</DataItem>\n";
    s += "          </DataItem>\n";
  }

  std::string xdmfGrid(hsize_t frame, double t_frame, hsize_t rows, const std::string& ref) const {
    const std::string ns = std::to_string(n);
    std::array<char, 16> name{};
    std::snprintf(name.data(), name.size(), "frame_%06llu", static_cast<unsigned long long>(frame));
    std::string s;
    s.reserve(3000);
    s += "      <Grid Name=\"" + std::string(name.data()) + "\" GridType=\"Uniform\">\n";
    s += "        <Time Value=\"" + exactDouble(t_frame) + "\"/>\n";
    s += "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + ns +
         "\" NodesPerElement=\"1\"/>\n";
    s += "        <Geometry GeometryType=\"XYZ\">\n";
    appendSlab(s, "position", frame, rows, ref);
    s += "        </Geometry>\n";
    for (const char* v : {"velocity", "angular_velocity"}) {
      s += "        <Attribute Name=\"" + std::string(v) + "\" AttributeType=\"Vector\" Center=\"Node\">\n";
      appendSlab(s, v, frame, rows, ref);
      s += "        </Attribute>\n";
    }
    s += "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    s += "          <DataItem Dimensions=\"" + ns + "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" +
         ref + ":/bodies/radius</DataItem>\n";
    s += "        </Attribute>\n";
    s += "        <Attribute Name=\"template\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    s += "          <DataItem Dimensions=\"" + ns + "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" +
         ref + ":/bodies/template</DataItem>\n";
    s += "        </Attribute>\n";
    s += "      </Grid>\n";
    return s;
  }

  /// Writes the partial companion with the frames written so far (none for
  /// a new file, those kept for a resumed one).
  void startXdmf() {
    errno = 0;
    xmf.open(xmf_part, std::ios::out | std::ios::trunc | std::ios::binary);
    if (!xmf) {
      const int err = errno;
      throw dem::InputError("cannot create output file '" + xmf_part + "'" +
                            (err != 0 ? std::string(": ") + std::strerror(err) : std::string()));
    }
    xmf << kXdmfHeader;
    for (hsize_t k = 0; k < t; ++k) xmf << xdmfGrid(k, times[k], t, h5_ref);
    xmf_footer_at = static_cast<std::streamoff>(xmf.tellp());
    xmf << kXdmfFooter << std::flush;
    if (!xmf) throw dem::InputError("cannot write output file '" + xmf_part + "'");
    // Reopen read/write so later frames can overwrite the footer in place.
    xmf.close();
    xmf.open(xmf_part, std::ios::in | std::ios::out | std::ios::binary);
    if (!xmf) throw dem::InputError("cannot reopen output file '" + xmf_part + "'");
  }

  /// Replaces the footer by the new grid plus the footer: O(1) per frame, and
  /// the file on disk is a complete document after every frame. The grid
  /// text is always longer than the footer, so nothing stale is left behind.
  void appendXdmfFrame() {
    const hsize_t k = t - 1;
    xmf.seekp(xmf_footer_at);
    xmf << xdmfGrid(k, times.back(), t, h5_ref);
    xmf_footer_at = static_cast<std::streamoff>(xmf.tellp());
    xmf << kXdmfFooter << std::flush;
    if (!xmf) throw std::runtime_error("cannot write output file '" + xmf_part + "'");
  }

  /// Writes the final .xmf (the final .h5 name and frame count in every HDF
  /// DataItem) via a temporary file and a rename, so the old file survives
  /// a failure here, and removes the partial one.
  void finalizeXdmf() {
    xmf.close();
    const std::string tmp = xmf_path + ".tmp";
    {
      std::ofstream out(tmp, std::ios::out | std::ios::trunc | std::ios::binary);
      out << kXdmfHeader;
      for (hsize_t k = 0; k < t; ++k) out << xdmfGrid(k, times[k], t, h5_ref_final);
      out << kXdmfFooter;
      out.flush();
      if (!out) throw std::runtime_error("cannot write output file '" + tmp + "'");
    }
    std::error_code ec;
    fs::rename(tmp, xmf_path, ec);
    if (ec) throw std::runtime_error("cannot rename '" + tmp + "' to '" + xmf_path + "': " + ec.message());
    fs::remove(xmf_part, ec);
  }

  /// complete: mark the file complete and give the pair their final names;
  /// otherwise only close the handles (the partial files stay as they are).
  void close(bool complete) {
    if (!open) return;
    open = false;  // idempotent even if something below fails
    {
      QuietHdf5Errors quiet;
      try {
        if (complete) {
          const long long one = 1;
          file->openAttribute("complete").write(H5::PredType::NATIVE_LLONG, &one);
        }
        file->flush(H5F_SCOPE_LOCAL);
        // Close every dataset first: with HDF5's default "weak" close degree
        // the file (and its lock) would otherwise stay open until they go.
        for (H5::DataSet* ds : {&time, &pos, &vel, &omega, &quat, &ekin, &epot, &c_offset, &c_count,
                                &c_a, &c_b, &c_overlap, &c_fn, &c_ft}) {
          ds->close();
        }
        file->close();
        file.reset();
      } catch (const H5::Exception& e) {
        ioFailure("closing the file", e);
      }
    }
    if (!complete) {
      if (xmf.is_open()) xmf.close();
      return;
    }
    std::error_code ec;
    fs::rename(part_path, path, ec);
    if (ec) throw std::runtime_error("cannot rename '" + part_path + "' to '" + path + "': " + ec.message());
    if (opt.xdmf) finalizeXdmf();
  }

  /// The file names and checks shared by a new and a resumed writer.
  void setNames(std::string p) {
    path = std::move(p);
    part_path = partialName(path);
    if (opt.xdmf) {
      if (fs::path(path).extension() == ".xmf") {
        throw dem::InputError("output file '" + path +
                              "' ends in .xmf, which is the name of its XDMF companion; use .h5");
      }
      xmf_path = fs::path(path).replace_extension(".xmf").string();
      xmf_part = fs::path(part_path).replace_extension(".xmf").string();
      h5_ref = xmlEscape(fs::path(part_path).filename().string());
      h5_ref_final = xmlEscape(fs::path(path).filename().string());
    }
    checkTarget(path);
    if (opt.xdmf) checkTarget(xmf_path);
  }
};

Hdf5Writer::Hdf5Writer(std::string path, std::span<const double> radius,
                       std::span<const int> body_template, OutputOptions opt)
    : impl_(std::make_unique<Impl>()) {
  if (radius.size() != body_template.size()) {
    throw std::invalid_argument("Hdf5Writer: radius has " + std::to_string(radius.size()) +
                                " entries but body_template has " + std::to_string(body_template.size()));
  }
  if (radius.empty()) throw std::invalid_argument("Hdf5Writer: no bodies to write");

  Impl& m = *impl_;
  m.opt = opt;
  m.n = radius.size();
  m.setNames(std::move(path));

  QuietHdf5Errors quiet;
  try {
    // Default file access (earliest library format, superblock v0): such a
    // file has no "open for writing" flag, so after a crash it opens without
    // h5clear. Do not switch to libver "latest" without revisiting that.
    m.file.emplace(m.part_path, H5F_ACC_TRUNC);
  } catch (const H5::Exception& e) {
    const std::string why = osReason(m.part_path);
    throw dem::InputError("cannot create HDF5 output file '" + m.part_path + "': " +
                          (why.empty() ? e.getDetailMsg() : why));
  }
  m.open = true;
  try {
    m.createLayout(radius, body_template);
    const long long zero = 0;  // set to 1 by close()
    m.file->createAttribute("complete", H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_LLONG, &zero);
    m.file->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    m.ioFailure("creating the layout", e);
  }
  if (opt.xdmf) m.startXdmf();
}

Hdf5Writer::~Hdf5Writer() = default;  // Impl::~Impl closes without throwing
Hdf5Writer::Hdf5Writer(Hdf5Writer&&) noexcept = default;
Hdf5Writer& Hdf5Writer::operator=(Hdf5Writer&&) noexcept = default;

void Hdf5Writer::setAttribute(const std::string& name, const AttributeValue& v) {
  if (!impl_ || !impl_->open) throw std::logic_error("Hdf5Writer::setAttribute after close()");
  if (name.empty()) throw std::invalid_argument("Hdf5Writer::setAttribute: empty name");
  Impl& m = *impl_;
  QuietHdf5Errors quiet;
  try {
    if (const auto* s = std::get_if<std::string>(&v)) {
      writeStringAttribute(*m.file, name, *s);
    } else {
      if (m.file->attrExists(name)) m.file->removeAttr(name);
      const H5::DataSpace scalar(H5S_SCALAR);
      if (const auto* d = std::get_if<double>(&v)) {
        m.file->createAttribute(name, H5::PredType::IEEE_F64LE, scalar).write(H5::PredType::NATIVE_DOUBLE, d);
      } else {
        const long long* i = std::get_if<long long>(&v);
        m.file->createAttribute(name, H5::PredType::STD_I64LE, scalar).write(H5::PredType::NATIVE_LLONG, i);
      }
    }
    m.file->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    m.ioFailure(("writing attribute '" + name + "'").c_str(), e);
  }
}

void Hdf5Writer::writeFrame(const OutputFrame& f) {
  if (!impl_ || !impl_->open) throw std::logic_error("Hdf5Writer::writeFrame after close()");
  Impl& m = *impl_;
  const auto check = [&](std::size_t size, const char* what) {
    if (size != m.n) {
      throw std::invalid_argument("Hdf5Writer::writeFrame: " + std::string(what) + " has " +
                                  std::to_string(size) + " entries, expected " + std::to_string(m.n));
    }
  };
  check(f.position.size(), "position");
  check(f.velocity.size(), "velocity");
  check(f.angular_velocity.size(), "angular_velocity");
  check(f.orientation.size(), "orientation");

  // Eigen stores quaternion coefficients as (x,y,z,w); the file uses (w,x,y,z).
  m.quat_buf.resize(m.n * 4);
  for (std::size_t i = 0; i < m.n; ++i) {
    const dem::Quat& q = f.orientation[i];
    double* o = &m.quat_buf[4 * i];
    o[0] = q.w();
    o[1] = q.x();
    o[2] = q.y();
    o[3] = q.z();
  }

  const hsize_t mc = m.opt.contacts ? f.contacts.size() : 0;
  if (m.opt.contacts) {
    m.a_buf.resize(mc);
    m.b_buf.resize(mc);
    m.overlap_buf.resize(mc);
    m.fn_buf.resize(mc * 3);
    m.ft_buf.resize(mc * 3);
    for (std::size_t i = 0; i < mc; ++i) {
      const dem::ContactRecord& c = f.contacts[i];
      m.a_buf[i] = c.body_a;
      m.b_buf[i] = c.body_b;
      m.overlap_buf[i] = c.overlap;
      for (int j = 0; j < 3; ++j) {
        m.fn_buf[3 * i + j] = c.normal_force[j];
        m.ft_buf[3 * i + j] = c.tangential_force[j];
      }
    }
  }

  const auto& D = H5::PredType::NATIVE_DOUBLE;
  const auto& I32 = H5::PredType::NATIVE_INT32;
  const auto& I64 = H5::PredType::NATIVE_INT64;
  QuietHdf5Errors quiet;
  try {
    // Contact rows and body arrays first, the per-frame scalars (/time last)
    // after them: a reader that trusts len(/time) never sees a half frame.
    if (m.opt.contacts) {
      appendRows(m.c_a, m.m_total, mc, m.a_buf.data(), I32);
      appendRows(m.c_b, m.m_total, mc, m.b_buf.data(), I32);
      appendRows(m.c_overlap, m.m_total, mc, m.overlap_buf.data(), D);
      appendRows(m.c_fn, m.m_total, mc, m.fn_buf.data(), D);
      appendRows(m.c_ft, m.m_total, mc, m.ft_buf.data(), D);
      const int64_t offset = static_cast<int64_t>(m.m_total);
      const int64_t count = static_cast<int64_t>(mc);
      appendRows(m.c_offset, m.t, 1, &offset, I64);
      appendRows(m.c_count, m.t, 1, &count, I64);
    }
    appendRows(m.pos, m.t, 1, f.position.data()->data(), D);
    appendRows(m.vel, m.t, 1, f.velocity.data()->data(), D);
    appendRows(m.omega, m.t, 1, f.angular_velocity.data()->data(), D);
    appendRows(m.quat, m.t, 1, m.quat_buf.data(), D);
    appendRows(m.ekin, m.t, 1, &f.kinetic_energy, D);
    appendRows(m.epot, m.t, 1, &f.potential_energy, D);
    appendRows(m.time, m.t, 1, &f.time, D);
    m.file->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    m.ioFailure(("writing frame " + std::to_string(m.t)).c_str(), e);
  }
  m.m_total += mc;
  m.t += 1;
  m.times.push_back(f.time);
  // Only after the HDF5 flush: the .xmf never references a frame that is
  // not on disk yet.
  if (m.opt.xdmf) m.appendXdmfFrame();
}

void Hdf5Writer::close() {
  if (impl_) impl_->close(true);
}

std::string Hdf5Writer::partialPath(const std::string& path) { return partialName(path); }

Hdf5Writer Hdf5Writer::resume(std::string path, std::size_t bodies, std::size_t frames, std::size_t contact_rows,
                              OutputOptions opt) {
  Hdf5Writer w;
  w.impl_ = std::make_unique<Impl>();
  Impl& m = *w.impl_;
  m.opt = opt;
  m.n = bodies;
  m.setNames(std::move(path));
  const std::string& p = m.part_path;
  const auto refuse = [&](const std::string& why) -> void {
    throw dem::InputError("cannot continue the output '" + p + "': " + why);
  };
  std::error_code ec;
  if (!fs::exists(p, ec))
    refuse(fs::exists(m.path, ec) ? "it is missing, and '" + m.path + "' is complete (the run had finished)"
                                  : "it is missing (moved or deleted?); start the run again without --resume");
  QuietHdf5Errors quiet;
  try {
    m.file.emplace(p, H5F_ACC_RDWR);
  } catch (const H5::Exception& e) {
    refuse("HDF5 cannot open it for writing (" + e.getDetailMsg() + ")");
  }
  m.open = true;
  const auto readLong = [&](const char* name) {
    long long v = -1;
    if (!m.file->attrExists(name)) refuse(std::string("it has no attribute '") + name + "'");
    m.file->openAttribute(name).read(H5::PredType::NATIVE_LLONG, &v);
    return v;
  };
  const auto series = [&](const char* name) {
    if (!H5Lexists(m.file->getId(), name, H5P_DEFAULT) ||
        H5Oexists_by_name(m.file->getId(), name, H5P_DEFAULT) <= 0)
      refuse(std::string("it has no dataset ") + name);
    return m.file->openDataSet(name);
  };
  /// Shrinks the first dimension of `ds` to `rows`, after checking it holds that many.
  const auto keep = [&](H5::DataSet& ds, hsize_t rows, const char* name) {
    H5::DataSpace sp = ds.getSpace();
    std::array<hsize_t, 3> dims{};
    sp.getSimpleExtentDims(dims.data());
    if (dims[0] < rows)
      refuse(std::string(name) + " has " + std::to_string(dims[0]) + " rows, the checkpoint expects " +
             std::to_string(rows));
    dims[0] = rows;
    if (H5Dset_extent(ds.getId(), dims.data()) < 0) refuse(std::string("cannot shorten ") + name);
  };
  try {
    {
      const H5::Attribute fa = m.file->openAttribute("format");
      std::string format;
      fa.read(fa.getStrType(), format);
      if (format != kFormatName) refuse("it is not a seeddem trajectory");
    }
    if (readLong("complete") != 0) refuse("it is marked complete");
    // Each series with the rows the checkpoint counted: frames, or contact rows.
    const hsize_t t = frames;
    struct Series {
      H5::DataSet* ds;
      const char* name;
      hsize_t rows;
    };
    std::vector<Series> all{{&m.time, "/time", t},
                            {&m.pos, "/bodies/position", t},
                            {&m.vel, "/bodies/velocity", t},
                            {&m.omega, "/bodies/angular_velocity", t},
                            {&m.quat, "/bodies/orientation", t},
                            {&m.ekin, "/energy/kinetic", t},
                            {&m.epot, "/energy/potential", t}};
    if (opt.contacts)
      all.insert(all.end(), {{&m.c_offset, "/contacts/offset", t},
                             {&m.c_count, "/contacts/count", t},
                             {&m.c_a, "/contacts/body_a", contact_rows},
                             {&m.c_b, "/contacts/body_b", contact_rows},
                             {&m.c_overlap, "/contacts/overlap", contact_rows},
                             {&m.c_fn, "/contacts/normal_force", contact_rows},
                             {&m.c_ft, "/contacts/tangential_force", contact_rows}});
    for (const Series& x : all) *x.ds = series(x.name);
    {
      std::array<hsize_t, 3> dims{};
      m.pos.getSpace().getSimpleExtentDims(dims.data());
      if (dims[1] != m.n)
        refuse("it has " + std::to_string(dims[1]) + " bodies, the run " + std::to_string(m.n));
    }
    for (const Series& x : all) keep(*x.ds, x.rows, x.name);
    m.times.resize(t);
    if (t > 0) {
      const H5::DataSpace fs_t = m.time.getSpace();
      const H5::DataSpace ms(1, &t);
      m.time.read(m.times.data(), H5::PredType::NATIVE_DOUBLE, ms, fs_t);
    }
    m.file->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    refuse("reading it failed (" + e.getDetailMsg() + ")");
  }
  m.t = frames;
  m.m_total = contact_rows;
  if (opt.xdmf) m.startXdmf();
  return w;
}

std::size_t Hdf5Writer::frames() const { return impl_ ? static_cast<std::size_t>(impl_->t) : 0; }
std::size_t Hdf5Writer::contactRows() const { return impl_ ? static_cast<std::size_t>(impl_->m_total) : 0; }
std::size_t Hdf5Writer::bodies() const { return impl_ ? static_cast<std::size_t>(impl_->n) : 0; }

const std::string& Hdf5Writer::path() const {
  static const std::string empty;
  return impl_ ? impl_->path : empty;
}

const std::string& Hdf5Writer::xdmfPath() const {
  static const std::string empty;
  return impl_ ? impl_->xmf_path : empty;
}

}  // namespace seeddem::metering
