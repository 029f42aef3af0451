// Tests for metering::Hdf5Writer: the file is read back with the HDF5 C++
// API and compared value by value with what was written (doubles must round
// trip bit-exactly), plus the XDMF companion, error paths and crash safety.
#include "metering/io/Hdf5Writer.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace seeddem::metering {
namespace {

namespace fs = std::filesystem;
using dem::ContactRecord;
using dem::Quat;
using dem::Vec3;

/// A fresh directory under the system temp dir, removed afterwards.
class Hdf5WriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("seeddem_h5_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

/// Known, distinct values for frame k of N bodies and the contact rows of that frame.
struct FrameData {
  double time = 0, ekin = 0, epot = 0;
  std::vector<Vec3> x, v, w;
  std::vector<Quat> q;
  std::vector<ContactRecord> c;

  OutputFrame view() const {
    OutputFrame f;
    f.time = time;
    f.position = x;
    f.velocity = v;
    f.angular_velocity = w;
    f.orientation = q;
    f.contacts = c;
    f.kinetic_energy = ekin;
    f.potential_energy = epot;
    return f;
  }
};

FrameData makeFrame(int k, int n, int contacts) {
  FrameData d;
  d.time = 1e-3 * (k + 1) + 1.0 / 3.0;  // not exactly representable on purpose
  d.ekin = 0.1 * k + 1e-7;
  d.epot = -2.5 * k - 1.0 / 7.0;
  for (int i = 0; i < n; ++i) {
    d.x.emplace_back(k + 0.1 * i, -0.2 * i, 1.0 / (i + 3));
    d.v.emplace_back(0.01 * k, 0.5 * i, -9.81 * k);
    d.w.emplace_back(100.0 * i, -k, 1e-9 * i);
    // Distinct, non-normalised coefficients expose any (w,x,y,z) reordering.
    d.q.emplace_back(Quat(1.0 + i, 2.0 + k, 3.0 + i * k, 4.0 - i));  // (w, x, y, z)
  }
  for (int j = 0; j < contacts; ++j) {
    ContactRecord r;
    r.body_a = j % n;
    r.body_b = (j % 2 == 0) ? -1 - j : (j + 1) % n;  // walls as -1-k
    r.overlap = 1e-5 * (j + 1) + k;
    r.normal_force = Vec3(j, k, 0.5 + j);
    r.tangential_force = Vec3(-j, 0.25 * k, 1.0 / (j + 1));
    d.c.push_back(r);
  }
  return d;
}

// --- HDF5 read helpers -------------------------------------------------------

std::vector<hsize_t> shapeOf(const H5::DataSet& ds) {
  const H5::DataSpace s = ds.getSpace();
  std::vector<hsize_t> dims(static_cast<std::size_t>(s.getSimpleExtentNdims()));
  s.getSimpleExtentDims(dims.data());
  return dims;
}

template <class T>
std::vector<T> readAll(const H5::H5File& f, const std::string& path, const H5::PredType& type,
                       std::vector<hsize_t>* shape = nullptr) {
  const H5::DataSet ds = f.openDataSet(path);
  const std::vector<hsize_t> dims = shapeOf(ds);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  std::vector<T> out(total);
  if (total > 0) ds.read(out.data(), type);
  if (shape) *shape = dims;
  return out;
}

std::vector<double> readDoubles(const H5::H5File& f, const std::string& path,
                                std::vector<hsize_t>* shape = nullptr) {
  return readAll<double>(f, path, H5::PredType::NATIVE_DOUBLE, shape);
}

std::string readStringAttr(const H5::H5Object& obj, const std::string& name) {
  const H5::Attribute a = obj.openAttribute(name);
  std::string s;
  a.read(a.getStrType(), s);
  return s;
}

bool exists(const H5::H5File& f, const std::string& path) {
  return H5Lexists(f.getId(), path.c_str(), H5P_DEFAULT) > 0;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t countOf(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

/// Minimal well-formedness check: every element is closed in order and the
/// document has a single root. Returns an empty string or the first problem.
std::string xmlProblem(const std::string& xml) {
  std::vector<std::string> stack;
  int roots = 0;
  for (std::size_t p = xml.find('<'); p != std::string::npos; p = xml.find('<', p + 1)) {
    const std::size_t e = xml.find('>', p);
    if (e == std::string::npos) return "unterminated tag at " + std::to_string(p);
    const std::string tag = xml.substr(p + 1, e - p - 1);
    if (tag.empty()) return "empty tag";
    if (tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) return "unexpected </" + name + ">";
      stack.pop_back();
      continue;
    }
    const std::string name = tag.substr(0, tag.find_first_of(" \t\n/"));
    if (stack.empty()) ++roots;
    if (tag.back() != '/') stack.push_back(name);
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  if (roots != 1) return std::to_string(roots) + " root elements";
  return {};
}

constexpr int kN = 4;
const std::vector<double> kRadius{0.004, 0.0045, 0.005, 0.0039};
const std::vector<int> kTemplate{0, 2, 1, 0};
const int kContacts[3] = {2, 0, 3};  // per frame, including an empty frame

std::vector<FrameData> writeThreeFrames(const std::string& path, OutputOptions opt = {}) {
  std::vector<FrameData> frames;
  Hdf5Writer w(path, kRadius, kTemplate, opt);
  for (int k = 0; k < 3; ++k) {
    frames.push_back(makeFrame(k, kN, kContacts[k]));
    w.writeFrame(frames.back().view());
    EXPECT_EQ(w.frames(), static_cast<std::size_t>(k + 1));
  }
  w.close();
  return frames;
}

// --- tests -----------------------------------------------------------------

TEST_F(Hdf5WriterTest, EveryDatasetRoundTrips) {
  const std::string path = file("run.h5");
  const std::vector<FrameData> frames = writeThreeFrames(path);

  const H5::H5File f(path, H5F_ACC_RDONLY);
  std::vector<hsize_t> shape;

  EXPECT_EQ(readDoubles(f, "/time", &shape).size(), 3u);
  EXPECT_EQ(shape, (std::vector<hsize_t>{3}));
  const auto time = readDoubles(f, "/time");
  const auto ekin = readDoubles(f, "/energy/kinetic", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{3}));
  const auto epot = readDoubles(f, "/energy/potential");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(time[k], frames[k].time);
    EXPECT_EQ(ekin[k], frames[k].ekin);
    EXPECT_EQ(epot[k], frames[k].epot);
  }

  const auto check_vec = [&](const std::string& ds, auto member) {
    std::vector<hsize_t> s;
    const auto got = readDoubles(f, ds, &s);
    ASSERT_EQ(s, (std::vector<hsize_t>{3, kN, 3})) << ds;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < kN; ++i)
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(got[(k * kN + i) * 3 + c], (frames[k].*member)[i][c]) << ds << " k=" << k << " i=" << i;
  };
  check_vec("/bodies/position", &FrameData::x);
  check_vec("/bodies/velocity", &FrameData::v);
  check_vec("/bodies/angular_velocity", &FrameData::w);

  const auto q = readDoubles(f, "/bodies/orientation", &shape);
  ASSERT_EQ(shape, (std::vector<hsize_t>{3, kN, 4}));
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < kN; ++i) {
      const Quat& e = frames[k].q[i];
      const double* g = &q[(k * kN + i) * 4];
      EXPECT_EQ(g[0], e.w());
      EXPECT_EQ(g[1], e.x());
      EXPECT_EQ(g[2], e.y());
      EXPECT_EQ(g[3], e.z());
    }
  }
  EXPECT_EQ(q[0], 1.0);  // body 0, frame 0: w = 1 + i
  EXPECT_EQ(q[1], 2.0);  // x = 2 + k

  EXPECT_EQ(readDoubles(f, "/bodies/radius", &shape), kRadius);
  EXPECT_EQ(shape, (std::vector<hsize_t>{kN}));
  EXPECT_EQ(readAll<int>(f, "/bodies/template", H5::PredType::NATIVE_INT), kTemplate);

  // Contacts: flat rows with per-frame offset/count.
  const auto offset = readAll<long long>(f, "/contacts/offset", H5::PredType::NATIVE_LLONG, &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{3}));
  const auto count = readAll<long long>(f, "/contacts/count", H5::PredType::NATIVE_LLONG);
  EXPECT_EQ(offset, (std::vector<long long>{0, 2, 2}));
  EXPECT_EQ(count, (std::vector<long long>{2, 0, 3}));
  EXPECT_EQ(f.openDataSet("/contacts/offset").getDataType().getSize(), 8u);
  EXPECT_EQ(f.openDataSet("/contacts/body_a").getDataType().getSize(), 4u);

  const auto a = readAll<int>(f, "/contacts/body_a", H5::PredType::NATIVE_INT, &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{5}));
  const auto b = readAll<int>(f, "/contacts/body_b", H5::PredType::NATIVE_INT);
  const auto ov = readDoubles(f, "/contacts/overlap");
  const auto fn = readDoubles(f, "/contacts/normal_force", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{5, 3}));
  const auto ft = readDoubles(f, "/contacts/tangential_force", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{5, 3}));
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(count[k], static_cast<long long>(frames[k].c.size()));
    for (long long j = 0; j < count[k]; ++j) {
      const ContactRecord& e = frames[k].c[static_cast<std::size_t>(j)];
      const auto row = static_cast<std::size_t>(offset[k] + j);
      EXPECT_EQ(a[row], e.body_a);
      EXPECT_EQ(b[row], e.body_b);
      EXPECT_EQ(ov[row], e.overlap);
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(fn[row * 3 + c], e.normal_force[c]);
        EXPECT_EQ(ft[row * 3 + c], e.tangential_force[c]);
      }
    }
  }
  EXPECT_EQ(b[offset[2]], -1);  // frame 2, contact 0 is with wall 0

  // Units on every dataset.
  const std::vector<std::pair<std::string, std::string>> units{
      {"/time", "s"},
      {"/bodies/position", "m"},
      {"/bodies/velocity", "m/s"},
      {"/bodies/angular_velocity", "rad/s"},
      {"/bodies/orientation", "1"},
      {"/bodies/radius", "m"},
      {"/bodies/template", "1"},
      {"/contacts/offset", "1"},
      {"/contacts/count", "1"},
      {"/contacts/body_a", "1"},
      {"/contacts/body_b", "1"},
      {"/contacts/overlap", "m"},
      {"/contacts/normal_force", "N"},
      {"/contacts/tangential_force", "N"},
      {"/energy/kinetic", "J"},
      {"/energy/potential", "J"}};
  for (const auto& [ds, unit] : units) {
    EXPECT_EQ(readStringAttr(f.openDataSet(ds), "units"), unit) << ds;
  }

  // Time series are extendible along the first dimension.
  const H5::DataSpace s = f.openDataSet("/bodies/position").getSpace();
  hsize_t dims[3], maxdims[3];
  s.getSimpleExtentDims(dims, maxdims);
  EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
  EXPECT_EQ(maxdims[1], static_cast<hsize_t>(kN));

  EXPECT_EQ(readStringAttr(f, "format"), Hdf5Writer::kFormatName);
}

TEST_F(Hdf5WriterTest, AttributesRoundTrip) {
  const std::string path = file("attrs.h5");
  {
    Hdf5Writer w(path, kRadius, kTemplate);
    w.setAttribute("dt", 2.5e-6);
    w.setAttribute("seed", 1234567890123LL);
    w.setAttribute("scenario", std::string("repose test, μr = 0.0042"));
    w.setAttribute("replaced", 1.0);
    w.setAttribute("replaced", std::string("now a string"));  // type may change
    w.writeFrame(makeFrame(0, kN, 1).view());
    w.close();
  }

  const H5::H5File f(path, H5F_ACC_RDONLY);
  double dt = 0;
  f.openAttribute("dt").read(H5::PredType::NATIVE_DOUBLE, &dt);
  EXPECT_EQ(dt, 2.5e-6);
  long long seed = 0;
  const H5::Attribute sa = f.openAttribute("seed");
  EXPECT_EQ(sa.getTypeClass(), H5T_INTEGER);
  sa.read(H5::PredType::NATIVE_LLONG, &seed);
  EXPECT_EQ(seed, 1234567890123LL);
  EXPECT_EQ(readStringAttr(f, "scenario"), "repose test, μr = 0.0042");
  EXPECT_EQ(readStringAttr(f, "replaced"), "now a string");
  long long version = 0;
  f.openAttribute("format_version").read(H5::PredType::NATIVE_LLONG, &version);
  EXPECT_EQ(version, Hdf5Writer::kFormatVersion);
  EXPECT_EQ(readDoubles(f, "/time").size(), 1u);
}

void expectInputErrorNaming(const std::string& path) {
  try {
    Hdf5Writer w(path, kRadius, kTemplate);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

TEST_F(Hdf5WriterTest, UnwritablePathThrowsInputErrorNamingIt) {
  expectInputErrorNaming("/nonexistent_dir/x.h5");
  expectInputErrorNaming(dir_.string());  // a directory
  const std::string sub = file("sub");
  fs::create_directories(sub);
  expectInputErrorNaming(sub);
  // Without xdmf the HDF5 path alone decides.
  EXPECT_THROW(Hdf5Writer("/nonexistent_dir/y.h5", kRadius, kTemplate, {.contacts = true, .xdmf = false}),
               dem::InputError);
  // The .h5 must not be its own XDMF companion.
  expectInputErrorNaming(file("out.xmf"));

  if (::geteuid() != 0) {  // root ignores permissions
    const fs::path ro = dir_ / "readonly";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    expectInputErrorNaming((ro / "x.h5").string());
    fs::permissions(ro, fs::perms::owner_all);
  }
}

TEST_F(Hdf5WriterTest, RejectsMismatchedSizesAndUseAfterClose) {
  EXPECT_THROW(Hdf5Writer(file("a.h5"), kRadius, std::vector<int>{0, 1}), std::invalid_argument);
  EXPECT_THROW(Hdf5Writer(file("b.h5"), std::vector<double>{}, std::vector<int>{}), std::invalid_argument);

  Hdf5Writer w(file("c.h5"), kRadius, kTemplate);
  EXPECT_THROW(w.writeFrame(makeFrame(0, kN + 1, 0).view()), std::invalid_argument);
  FrameData d = makeFrame(0, kN, 0);
  d.q.pop_back();
  EXPECT_THROW(w.writeFrame(d.view()), std::invalid_argument);
  EXPECT_EQ(w.frames(), 0u);
  w.writeFrame(makeFrame(0, kN, 2).view());
  w.close();
  w.close();  // idempotent
  EXPECT_THROW(w.writeFrame(makeFrame(1, kN, 0).view()), std::logic_error);
  EXPECT_THROW(w.setAttribute("x", 1.0), std::logic_error);
  EXPECT_EQ(w.frames(), 1u);
}

TEST_F(Hdf5WriterTest, XdmfHasOneGridPerFrameAndReferencesTheH5File) {
  const std::string path = file("run.h5");
  writeThreeFrames(path);
  const std::string xmf = file("run.xmf");
  ASSERT_TRUE(fs::exists(xmf));
  EXPECT_FALSE(fs::exists(xmf + ".tmp"));
  const std::string text = slurp(xmf);

  EXPECT_EQ(xmlProblem(text), "") << text;
  EXPECT_EQ(countOf(text, "<Grid "), 4u);  // the temporal collection + 3 frames
  EXPECT_EQ(countOf(text, "GridType=\"Uniform\""), 3u);
  EXPECT_EQ(countOf(text, "CollectionType=\"Temporal\""), 1u);
  EXPECT_EQ(countOf(text, "<Time Value="), 3u);
  EXPECT_EQ(countOf(text, "TopologyType=\"Polyvertex\" NumberOfElements=\"4\""), 3u);
  // Relative file name only, so the pair can be moved together.
  EXPECT_EQ(countOf(text, ">run.h5:/bodies/position<"), 3u);
  EXPECT_EQ(text.find(dir_.string()), std::string::npos);
  for (const char* a : {"\"velocity\"", "\"angular_velocity\"", "\"radius\""}) {
    EXPECT_EQ(countOf(text, std::string("<Attribute Name=") + a), 3u) << a;
  }
  // Frame k selects row k of the T x N x 3 datasets, and the final file
  // declares the final T everywhere.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NE(text.find(">" + std::to_string(k) + " 0 0  1 1 1  1 4 3<"), std::string::npos) << k;
  }
  EXPECT_EQ(countOf(text, "Dimensions=\"3 4 3\""), 9u);  // 3 frames x (position, velocity, omega)
}

TEST_F(Hdf5WriterTest, ContactsCanBeOmittedAndXdmfSwitchedOff) {
  const std::string path = file("nocontacts.h5");
  const std::vector<FrameData> frames = writeThreeFrames(path, {.contacts = false, .xdmf = false});
  EXPECT_FALSE(fs::exists(file("nocontacts.xmf")));
  const H5::H5File f(path, H5F_ACC_RDONLY);
  EXPECT_FALSE(exists(f, "/contacts"));
  EXPECT_TRUE(exists(f, "/bodies/position"));
  EXPECT_TRUE(exists(f, "/energy/kinetic"));
  const auto x = readDoubles(f, "/bodies/position");
  ASSERT_EQ(x.size(), 3u * kN * 3);
  EXPECT_EQ(x.back(), frames[2].x[kN - 1][2]);
}

TEST_F(Hdf5WriterTest, MovedWriterKeepsWriting) {
  const std::string path = file("moved.h5");
  Hdf5Writer a(path, kRadius, kTemplate);
  a.writeFrame(makeFrame(0, kN, 1).view());
  Hdf5Writer b = std::move(a);
  b.writeFrame(makeFrame(1, kN, 1).view());
  EXPECT_EQ(b.frames(), 2u);
  b.close();
  const H5::H5File f(path, H5F_ACC_RDONLY);
  EXPECT_EQ(readDoubles(f, "/time").size(), 2u);
  EXPECT_EQ(countOf(slurp(file("moved.xmf")), "GridType=\"Uniform\""), 2u);
}

long long completeFlag(const H5::H5File& f) {
  long long v = -1;
  f.openAttribute("complete").read(H5::PredType::NATIVE_LLONG, &v);
  return v;
}

// A process that dies without close() must leave every completed frame
// readable, in the partial .h5 and its .xmf, marked incomplete, and no file
// under the final name.
TEST_F(Hdf5WriterTest, CrashLeavesCompletedFramesReadable) {
  // Needs the default "fast" death-test style (fork): the child must see dir_.
  const std::string path = file("crash.h5");
  EXPECT_EXIT(
      {
        Hdf5Writer w(path, kRadius, kTemplate);
        w.setAttribute("dt", 1e-5);
        w.writeFrame(makeFrame(0, kN, 2).view());
        w.writeFrame(makeFrame(1, kN, 0).view());
        std::_Exit(7);  // no close(), no destructors
      },
      ::testing::ExitedWithCode(7), "");

  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(file("crash.xmf")));
  ASSERT_EQ(Hdf5Writer::partialPath(path), file("crash.partial.h5"));
  const H5::H5File f(file("crash.partial.h5"), H5F_ACC_RDONLY);
  EXPECT_EQ(completeFlag(f), 0);
  const auto time = readDoubles(f, "/time");
  ASSERT_EQ(time.size(), 2u);
  EXPECT_EQ(time[1], makeFrame(1, kN, 0).time);
  const auto x = readDoubles(f, "/bodies/position");
  ASSERT_EQ(x.size(), 2u * kN * 3);
  EXPECT_EQ(x[kN * 3], makeFrame(1, kN, 0).x[0][0]);
  EXPECT_EQ(readAll<long long>(f, "/contacts/count", H5::PredType::NATIVE_LLONG),
            (std::vector<long long>{2, 0}));
  EXPECT_EQ(readDoubles(f, "/contacts/overlap").size(), 2u);

  const std::string text = slurp(file("crash.partial.xmf"));
  EXPECT_EQ(xmlProblem(text), "") << text;
  EXPECT_EQ(countOf(text, "GridType=\"Uniform\""), 2u);
  EXPECT_EQ(countOf(text, ">crash.partial.h5:/bodies/position<"), 2u);  // the partial pair opens together
}

// A writer destroyed without close() (a run that failed) leaves the same:
// the partial file, marked incomplete; close() marks it complete under the
// final name and removes the partial pair.
TEST_F(Hdf5WriterTest, OnlyCloseMarksTheFileCompleteUnderItsFinalName) {
  const std::string path = file("run.h5");
  {
    Hdf5Writer w(path, kRadius, kTemplate);
    w.writeFrame(makeFrame(0, kN, 1).view());
  }
  EXPECT_FALSE(fs::exists(path));
  {
    const H5::H5File f(file("run.partial.h5"), H5F_ACC_RDONLY);
    EXPECT_EQ(completeFlag(f), 0);
    EXPECT_EQ(readDoubles(f, "/time").size(), 1u);
  }
  writeThreeFrames(path);
  EXPECT_FALSE(fs::exists(file("run.partial.h5")));
  EXPECT_FALSE(fs::exists(file("run.partial.xmf")));
  const H5::H5File f(path, H5F_ACC_RDONLY);
  EXPECT_EQ(completeFlag(f), 1);
  EXPECT_EQ(readDoubles(f, "/time").size(), 3u);
}

// A file another program holds open (a ParaView or h5py session) is not
// truncated under it: the new run writes its partial file and replaces the
// old one by a rename at the end; the reader keeps reading the old data.
TEST_F(Hdf5WriterTest, AFileHeldOpenByAReaderIsReplacedAtTheEnd) {
  const std::string path = file("held.h5");
  writeThreeFrames(path);
  const H5::H5File old(path, H5F_ACC_RDONLY);
  const auto before = readDoubles(old, "/bodies/position");
  {
    Hdf5Writer w(path, kRadius, kTemplate);
    w.writeFrame(makeFrame(5, kN, 0).view());
    EXPECT_EQ(readDoubles(old, "/bodies/position"), before) << "the old file changed while the new one was written";
    w.close();
  }
  EXPECT_EQ(readDoubles(old, "/time").size(), 3u);
  EXPECT_EQ(readDoubles(old, "/bodies/position"), before);
  const H5::H5File now(path, H5F_ACC_RDONLY);
  const auto time = readDoubles(now, "/time");
  ASSERT_EQ(time.size(), 1u);
  EXPECT_EQ(time[0], makeFrame(5, kN, 0).time);
}

// A resumed writer keeps the frames and contact rows a checkpoint counted
// and drops those written after it, so the continued file equals the file of
// an uninterrupted writer value for value.
TEST_F(Hdf5WriterTest, AResumedFileKeepsTheCheckpointedFramesAndEqualsAnUninterruptedOne) {
  const std::string ref = file("ref.h5"), cut = file("cut.h5");
  const int contacts[5] = {2, 0, 3, 1, 4};
  {
    Hdf5Writer w(ref, kRadius, kTemplate);
    for (int k = 0; k < 5; ++k) w.writeFrame(makeFrame(k, kN, contacts[k]).view());
    w.close();
  }
  std::size_t frames = 0, rows = 0;
  {
    Hdf5Writer w(cut, kRadius, kTemplate);
    for (int k = 0; k < 2; ++k) w.writeFrame(makeFrame(k, kN, contacts[k]).view());
    frames = w.frames();
    rows = w.contactRows();  // what a checkpoint here saves
    w.writeFrame(makeFrame(2, kN, contacts[2]).view());  // written after it, then killed
  }
  EXPECT_EQ(rows, 2u);
  // Refusals first: another body count, more frames than the file has, no partial file.
  EXPECT_THROW((void)Hdf5Writer::resume(cut, kN + 1, frames, rows), dem::InputError);
  EXPECT_THROW((void)Hdf5Writer::resume(cut, kN, 7, rows), dem::InputError);
  try {
    (void)Hdf5Writer::resume(file("never.h5"), kN, 0, 0);
    ADD_FAILURE() << "resumed a file that does not exist";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("never.partial.h5"), std::string::npos) << e.what();
  }
  {
    Hdf5Writer w = Hdf5Writer::resume(cut, kN, frames, rows);
    EXPECT_EQ(w.frames(), 2u);
    for (int k = 2; k < 5; ++k) w.writeFrame(makeFrame(k, kN, contacts[k]).view());
    w.close();
  }
  const H5::H5File a(ref, H5F_ACC_RDONLY), b(cut, H5F_ACC_RDONLY);
  for (const char* d : {"/time", "/bodies/position", "/bodies/velocity", "/bodies/angular_velocity",
                        "/bodies/orientation", "/energy/kinetic", "/energy/potential", "/contacts/overlap",
                        "/contacts/normal_force", "/contacts/tangential_force"}) {
    std::vector<hsize_t> sa, sb;
    const auto va = readDoubles(a, d, &sa), vb = readDoubles(b, d, &sb);
    EXPECT_EQ(sa, sb) << d;
    EXPECT_EQ(va, vb) << d;
  }
  for (const char* d : {"/contacts/offset", "/contacts/count"})
    EXPECT_EQ(readAll<long long>(a, d, H5::PredType::NATIVE_LLONG), readAll<long long>(b, d, H5::PredType::NATIVE_LLONG))
        << d;
  EXPECT_EQ(completeFlag(b), 1);
  EXPECT_EQ(slurp(file("ref.xmf")).size(), slurp(file("cut.xmf")).size());  // same text but the file name
  // A complete file is not continued.
  try {
    (void)Hdf5Writer::resume(cut, kN, 5, 10);
    ADD_FAILURE() << "resumed a complete file";
  } catch (const dem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("complete"), std::string::npos) << e.what();
  }
}

// Twenty frames of 10 000 bodies and 20 000 contacts are written whole. The
// time per frame is printed and recorded as a test property (a figure, not
// an assertion: no test depends on a wall-clock threshold, issue 23).
TEST_F(Hdf5WriterTest, TenThousandBodyFramesAreWrittenWhole) {
  constexpr int n = 10000, frames = 20, contacts = 20000;
  const std::vector<double> radius(n, 0.004);
  const std::vector<int> templ(n, 1);
  const FrameData d = makeFrame(1, n, contacts);
  Hdf5Writer w(file("big.h5"), radius, templ);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) {
    OutputFrame f = d.view();
    f.time = k;
    w.writeFrame(f);
  }
  const auto t1 = std::chrono::steady_clock::now();
  w.close();
  const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count() / frames;
  std::printf("[ timing   ] N=%d, M=%d contacts: %.2f ms per frame (incl. flush)\n", n, contacts, ms);
  RecordProperty("ms_per_frame", std::to_string(ms));
  const H5::H5File f(file("big.h5"), H5F_ACC_RDONLY);
  std::vector<hsize_t> shape;
  readDoubles(f, "/bodies/velocity", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{frames, n, 3}));
  EXPECT_EQ(readDoubles(f, "/contacts/overlap").size(), static_cast<std::size_t>(frames * contacts));
}

}  // namespace
}  // namespace seeddem::metering
