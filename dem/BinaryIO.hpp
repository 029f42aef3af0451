#pragma once
// Raw binary I/O of plain values, vectors of them and strings, for restart
// files (Simulation::saveState, the repose checkpoint). The bytes are those
// of this build on this machine: a restart file, not an archive format.
#include "dem/Types.hpp"

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

namespace seeddem::dem::bin {

/// Eigen's fixed-size types declare copy constructors, so they are not
/// "trivially copyable" by the trait, but they are standard-layout arrays of
/// doubles without resources: byte copies are exact.
template <class T>
constexpr bool kPlainBytes =
    std::is_trivially_copyable_v<T> || (std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>);

template <class T>
void put(std::ostream& o, const T& v) {
  static_assert(kPlainBytes<T>);
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <class T>
void putVec(std::ostream& o, const std::vector<T>& v) {
  static_assert(kPlainBytes<T>);
  put(o, static_cast<std::uint64_t>(v.size()));
  if (!v.empty()) o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

inline void putString(std::ostream& o, const std::string& s) {
  put(o, static_cast<std::uint64_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}

/// Reads one value; throws InputError naming `what` on a short read.
template <class T>
void get(std::istream& in, T& v, const std::string& what) {
  static_assert(kPlainBytes<T>);
  if (!in.read(reinterpret_cast<char*>(&v), sizeof(T))) throw InputError("file ends in " + what);
}

/// Reads a vector of at most `max_size` entries (a guard against a damaged size).
template <class T>
void getVec(std::istream& in, std::vector<T>& v, const std::string& what, std::uint64_t max_size) {
  std::uint64_t n = 0;
  get(in, n, what);
  if (n > max_size) throw InputError("implausible size of " + what);
  v.resize(static_cast<size_t>(n));
  if (n && !in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T))))
    throw InputError("file ends in " + what);
}

inline std::string getString(std::istream& in, const std::string& what, std::uint64_t max_size = 1u << 24) {
  std::uint64_t n = 0;
  get(in, n, what);
  if (n > max_size) throw InputError("implausible size of " + what);
  std::string s(static_cast<size_t>(n), '\0');
  if (n && !in.read(s.data(), static_cast<std::streamsize>(n))) throw InputError("file ends in " + what);
  return s;
}

}  // namespace seeddem::dem::bin
