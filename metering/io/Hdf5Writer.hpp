#pragma once
// Trajectory output: one HDF5 file per run plus an XDMF companion (.xmf) so
// ParaView opens the bodies as a time series of points. The file layout is
// documented in docs/output.md; keep the two in step.
//
// All data is SI (m, m/s, rad/s, N, J, s); every dataset carries its unit as
// a string attribute "units". Serial HDF5 is not thread-safe: call a writer
// from one thread only (the simulation's observer thread).
#include "dem/ContactRecord.hpp"
#include "dem/Types.hpp"

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <variant>

namespace seeddem::metering {

/// One output frame: views into the simulation's state arrays (no copies are
/// kept after writeFrame returns). All body spans have N entries.
struct OutputFrame {
  double time = 0;                                                  ///< [s]
  std::span<const dem::Vec3> position, velocity, angular_velocity;  ///< [m], [m/s], [rad/s] (world)
  std::span<const dem::Quat> orientation;                           ///< body -> world, written as (w,x,y,z)
  std::span<const dem::ContactRecord> contacts;                     ///< M rows, may be empty
  double kinetic_energy = 0, potential_energy = 0;                  ///< [J]
};

struct OutputOptions {
  bool contacts = true;  ///< write the /contacts group
  bool xdmf = true;      ///< write the .xmf companion next to the .h5 file
};

using AttributeValue = std::variant<double, long long, std::string>;

/// Writing goes to a partial file beside the output ("run.h5" is written as
/// "run.partial.h5", its companion as "run.partial.xmf"), whose root
/// attribute "complete" is 0; close() sets it to 1 and renames the pair to
/// their final names. So a file another program holds open (ParaView, h5py)
/// is never truncated under it, only replaced at the end, and a run that
/// stops early (killed, failed) leaves the partial file: readable, with every
/// frame written so far, and marked incomplete.
class Hdf5Writer {
 public:
  /// Format tag written as root attributes "format" / "format_version"; bump
  /// the version when the layout changes incompatibly.
  static constexpr const char* kFormatName = "seeddem-trajectory";
  static constexpr long long kFormatVersion = 1;

  /// Creates (or truncates) partialPath(`path`) and, with opt.xdmf, its
  /// companion (the extension replaced by ".xmf"). `radius` [m] is a display
  /// radius per body (volume-equivalent), `body_template` the clump template
  /// index per body; both have N >= 1 entries and fix N for every frame.
  /// Throws dem::InputError naming the path if a file cannot be created
  /// (missing directory, no permission, path is a directory, path ends in
  /// ".xmf" with xdmf on), so a run fails before any simulation work.
  /// Throws std::invalid_argument if the spans differ in size or are empty.
  Hdf5Writer(std::string path, std::span<const double> radius,
             std::span<const int> body_template, OutputOptions opt = {});
  /// Reopens the partial file of an interrupted run (partialPath(`path`))
  /// to continue it: keeps its first `frames` frames and `contact_rows`
  /// contact rows (those a checkpoint saw) and drops anything written after
  /// them, so the continued file holds exactly what an uninterrupted run
  /// writes. Throws dem::InputError naming the file if it is missing, not a
  /// seeddem trajectory, already complete, for another body count or
  /// shorter than `frames`.
  static Hdf5Writer resume(std::string path, std::size_t bodies, std::size_t frames, std::size_t contact_rows,
                           OutputOptions opt = {});
  /// "dir/run.partial.h5" for "dir/run.h5": where the file is written until close().
  static std::string partialPath(const std::string& path);

  /// Closes the HDF5 file without close()'s completion: the partial file
  /// stays, marked incomplete. Never throws (errors go to stderr).
  ~Hdf5Writer();
  Hdf5Writer(Hdf5Writer&&) noexcept;
  Hdf5Writer& operator=(Hdf5Writer&&) noexcept;
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  /// Sets (or replaces) an attribute of the root group, e.g. run parameters.
  /// Strings are stored as variable-length UTF-8, integers as int64.
  void setAttribute(const std::string& name, const AttributeValue& v);

  /// Appends one frame and flushes the file, so a crash leaves all frames
  /// written so far readable. Throws std::invalid_argument if a body span's
  /// size is not N, std::runtime_error (naming the path) on an I/O error,
  /// std::logic_error after close().
  void writeFrame(const OutputFrame& f);

  /// Marks the file complete, closes it, renames it to its final name and
  /// writes the final .xmf there. Idempotent.
  void close();

  std::size_t frames() const;       ///< frames written so far
  std::size_t contactRows() const;  ///< contact rows written so far (all frames)
  std::size_t bodies() const;       ///< N
  const std::string& path() const;  ///< the final .h5 path, as given
  /// Path of the XDMF companion (empty if OutputOptions::xdmf is false).
  const std::string& xdmfPath() const;

 private:
  Hdf5Writer() = default;  // for resume()
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seeddem::metering
